// Field network throughput: BM_Field_Eval, BM_Field_EvalGrad and BM_Field_ParamGrad (training) per backend and batch, on the
// shipped pose field (21 joints x 4 inputs; the tests' random network of the same architecture when
// the model file is absent), and BM_Peak_FMA, the machine's fp32 FMA rate in the same run. Items are
// samples; the counter flops_per_item counts 2 per multiply-add of the dense layers.
// Run: build/bench_fields --benchmark_out=results/bench/fields.json --benchmark_out_format=json
#include <benchmark/benchmark.h>

#include <omp.h>

#include <functional>
#include <random>
#include <string>

#include "host/model/model.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/mlp/evaluator_dispatch.hpp"
#include "kernels/projection/rmf_grad.hpp"
#include "kernels/vulkan/evaluator_vulkan.hpp"
#include "random_net.hpp"

using namespace nrmf::mlp;

namespace {

FieldNet net() {
  try {
    return nrmf::load_model(NRMF_SOURCE_DIR "/models/nrmf.h5").field(nrmf::FieldKind::Pose);
  } catch (const std::exception&) {
    return nrmf::test::random_net(4, 1);
  }
}

// Multiply-adds of every dense layer, forward; the input gradient costs the same again.
double forward_flops(const FieldNet& n) {
  double macs = 0;
  for (const auto* layers : {&n.enc1, &n.enc2, &n.dec})
    for (const LayerView& v : *layers) macs += double(v.in) * v.out;
  return 2 * macs;
}

const FieldNet& bench_net() {
  static const FieldNet n = net();
  return n;
}

// The timed loop every backend shares; after_call (may be null) runs after each evaluation and
// returns seconds of device time to report.
template <bool Grad>
void measure(benchmark::State& state, FieldEvaluator& e, const std::function<double()>& after_call) {
  const FieldNet& n = bench_net();
  const int batch = int(state.range(0));
  std::mt19937 rng(1);
  std::normal_distribution<float> g(0, 0.5f);
  std::vector<float> x(size_t(batch) * n.spec.input_size()), f(batch), dx(Grad ? x.size() : 0);
  for (auto& v : x) v = g(rng);
  double device = 0;
  for (auto _ : state) {
    if (Grad)
      e.forward_grad(x.data(), batch, f.data(), dx.data());
    else
      e.forward(x.data(), batch, f.data());
    benchmark::DoNotOptimize(f.data());
    if (after_call) device += after_call();
  }
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["flops_per_item"] = forward_flops(n) * (Grad ? 2 : 1);
  if (device > 0) state.counters["device_s_per_call"] = device / double(state.iterations());
}

template <bool Grad>
void run(benchmark::State& state, std::unique_ptr<FieldEvaluator> (*make)(const FieldNet&)) {
  auto e = make(bench_net());
  measure<Grad>(state, *e, nullptr);
}

// One Vulkan context for the whole program; benchmarks skip with a message when none opens.
nrmf::vk::Context* vulkan() {
  static std::unique_ptr<nrmf::vk::Context> ctx = [] {
    try {
      nrmf::vk::ContextOptions o;
      o.quiet = true;
      auto c = std::make_unique<nrmf::vk::Context>(o);
      benchmark::AddCustomContext("vulkan_device", c->device_info().name);
      return c;
    } catch (const std::exception& e) {
      benchmark::AddCustomContext("vulkan_device", std::string("none: ") + e.what());
      return std::unique_ptr<nrmf::vk::Context>();
    }
  }();
  return ctx.get();
}

template <bool Grad>
void run_vulkan(benchmark::State& state) {
  if (!vulkan()) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  nrmf::vk::VulkanFieldEvaluator e(bench_net(), *vulkan(), nrmf::FieldKind::Pose);
  // Timestamp queries cover every submission of a call (a batch above the capacity takes several).
  measure<Grad>(state, e, [&] { return e.device_seconds(); });
}

// BM_Project: a batch of noisy poses projected with the default options (30 iterations at most).
void project(benchmark::State& state, int backend) {
  const FieldNet& n = bench_net();
  const int batch = int(state.range(0));
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0, 0.5);
  std::vector<nrmf::Quatd> theta0(size_t(batch) * 21);
  for (auto& q : theta0) q = nrmf::so3::canonical_hemisphere(nrmf::so3::exp_quat(Eigen::Vector3d(g(rng), g(rng), g(rng))));
  nrmf::ProjectionOptions o;
  if (backend == 2 && !vulkan()) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  // The evaluator runs the loop where its backend does: on the device for Vulkan.
  std::unique_ptr<FieldEvaluator> e = backend == 0   ? make_reference_evaluator(n)
                                      : backend == 1 ? make_fast_evaluator(n)
                                                     : nrmf::vk::make_vulkan_evaluator(n, *vulkan(), nrmf::FieldKind::Pose);
  for (auto _ : state) {
    auto theta = theta0;
    benchmark::DoNotOptimize(nrmf::project_poses(*e, theta.data(), batch, o).data());
  }
}
void BM_Project_reference(benchmark::State& s) { project(s, 0); }
void BM_Project_cpu(benchmark::State& s) { project(s, 1); }
void BM_Project_vulkan(benchmark::State& s) { project(s, 2); }

// 12 independent chains of vector FMAs per thread on every core: the fp32 peak the field kernels
// are measured against (2 flops per lane per FMA), with the widest FMA the CPU has (AVX-512, else
// AVX2). Only these functions are compiled for those sets, and each runs only where the CPU has it.
typedef float Lanes16 __attribute__((vector_size(64)));
typedef float Lanes8 __attribute__((vector_size(32)));
// A macro, not a template: a target attribute does not reach an inlined template body.
#define NRMF_FMA_CHAINS(NAME, TARGET, L)                                              \
  __attribute__((target(TARGET))) float NAME(long steps) {                            \
    constexpr int kChains = 12;                                                       \
    L a[kChains], b = L{} + 0.999f, c = L{} + 1e-4f;                                  \
    for (int i = 0; i < kChains; ++i) a[i] = L{} + float(i) * 1e-3f;                  \
    for (long it = 0; it < steps; ++it) {                                             \
      _Pragma("GCC unroll 12") for (int i = 0; i < kChains; ++i) a[i] = a[i] * b + c; \
      asm volatile("" : "+v"(b));                                                     \
    }                                                                                 \
    float sum = 0;                                                                    \
    for (int i = 0; i < kChains; ++i) sum += a[i][0];                                 \
    return sum;                                                                       \
  }
NRMF_FMA_CHAINS(fma_chains_avx512, "avx512f,fma", Lanes16)
NRMF_FMA_CHAINS(fma_chains_avx2, "avx2,fma", Lanes8)

void BM_Peak_FMA(benchmark::State& state) {
  // The field kernel's own width (NRMF_CPU_KERNEL=avx2 measures the AVX2 kernel against the AVX2 peak).
  const bool wide = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma") && std::string(tiled_kernel_isa()) == "avx512";
  if (!wide && !(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))) {
    state.SkipWithError("the peak is measured with AVX-512 or AVX2 FMAs; this CPU has neither");
    return;
  }
  constexpr int kChains = 12;
  const int lanes = wide ? 16 : 8;
  const long steps = 2000000;
  int threads = 1;
  for (auto _ : state) {
#pragma omp parallel
    {
#pragma omp single
      threads = omp_get_num_threads();
      benchmark::DoNotOptimize(wide ? fma_chains_avx512(steps) : fma_chains_avx2(steps));
    }
  }
  const double flops = double(steps) * kChains * lanes * 2 * threads;
  state.counters["flops"] = benchmark::Counter(flops * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["threads"] = threads;
  state.counters["lanes"] = lanes;
}

// Training's pass: values, then parameter gradients for per-sample seeds; items are samples and
// flops_per_item counts the forward, the backward to the activations and the weight products.
void param_grads(benchmark::State& state, std::unique_ptr<FieldEvaluator> (*make)(const FieldNet&)) {
  const FieldNet& n = bench_net();
  auto e = make(n);
  const int batch = int(state.range(0));
  std::mt19937 rng(1);
  std::normal_distribution<float> g(0, 0.5f);
  std::vector<float> x(size_t(batch) * n.spec.input_size()), f(batch), seed(batch), grad(n.param_count());
  for (auto& v : x) v = g(rng);
  for (int i = 0; i < batch; ++i) seed[i] = (i % 2 ? 1.0f : -1.0f) / float(batch);
  for (auto _ : state) {
    e->backward_params(x.data(), batch, seed.data(), f.data(), grad.data());
    benchmark::DoNotOptimize(grad.data());
  }
  state.SetItemsProcessed(state.iterations() * batch);
  state.counters["flops_per_item"] = forward_flops(n) * 3;
}

void BM_Field_ParamGrad_cpu(benchmark::State& s) { param_grads(s, &make_fast_evaluator); }
void BM_Field_ParamGrad_eigen(benchmark::State& s) { param_grads(s, &make_eigen_evaluator); }
void BM_Field_Eval_reference(benchmark::State& s) { run<false>(s, &make_reference_evaluator); }
void BM_Field_Eval_cpu(benchmark::State& s) { run<false>(s, &make_fast_evaluator); }
void BM_Field_EvalGrad_reference(benchmark::State& s) { run<true>(s, &make_reference_evaluator); }
void BM_Field_EvalGrad_cpu(benchmark::State& s) { run<true>(s, &make_fast_evaluator); }
void BM_Field_EvalGrad_eigen(benchmark::State& s) { run<true>(s, &make_eigen_evaluator); }
void BM_Field_Eval_vulkan(benchmark::State& s) { run_vulkan<false>(s); }
void BM_Field_EvalGrad_vulkan(benchmark::State& s) { run_vulkan<true>(s); }

}  // namespace

BENCHMARK(BM_Peak_FMA)->Name("BM_Peak_FMA")->UseRealTime()->MinTime(0.5);
// Slow backends at large batches run a single iteration (seconds each on lavapipe or the reference).
BENCHMARK(BM_Field_Eval_reference)->Name("BM_Field_Eval/reference")->Arg(1)->Arg(64)->Arg(1024);
BENCHMARK(BM_Field_Eval_reference)->Name("BM_Field_Eval/reference")->Arg(8192)->Arg(65536)->Iterations(1)->UseRealTime();
BENCHMARK(BM_Field_Eval_cpu)->Name("BM_Field_Eval/cpu")->Arg(1)->Arg(64)->Arg(512)->Arg(1024)->Arg(8192)->Arg(65536);
BENCHMARK(BM_Field_Eval_vulkan)->Name("BM_Field_Eval/vulkan")->Arg(1)->Arg(64)->Arg(1024)->Iterations(3)->UseRealTime();
BENCHMARK(BM_Field_Eval_vulkan)->Name("BM_Field_Eval/vulkan")->Arg(8192)->Iterations(3)->UseRealTime();
BENCHMARK(BM_Field_Eval_vulkan)->Name("BM_Field_Eval/vulkan")->Arg(65536)->Iterations(1)->UseRealTime();
BENCHMARK(BM_Field_EvalGrad_reference)->Name("BM_Field_EvalGrad/reference")->Arg(1)->Arg(64)->Arg(1024);
BENCHMARK(BM_Field_EvalGrad_reference)->Name("BM_Field_EvalGrad/reference")->Arg(8192)->Arg(65536)->Iterations(1)->UseRealTime();
BENCHMARK(BM_Field_EvalGrad_cpu)->Name("BM_Field_EvalGrad/cpu")->Arg(1)->Arg(16)->Arg(64)->Arg(512)->Arg(1024)->Arg(8192)->Arg(65536);
BENCHMARK(BM_Field_EvalGrad_eigen)->Name("BM_Field_EvalGrad/cpu-eigen")->Arg(1)->Arg(16)->Arg(64)->Arg(512)->Arg(8192);
BENCHMARK(BM_Field_EvalGrad_vulkan)->Name("BM_Field_EvalGrad/vulkan")->Arg(1)->Arg(64)->Arg(1024)->Iterations(3)->UseRealTime();
BENCHMARK(BM_Field_EvalGrad_vulkan)->Name("BM_Field_EvalGrad/vulkan")->Arg(8192)->Iterations(3)->UseRealTime();
BENCHMARK(BM_Field_EvalGrad_vulkan)->Name("BM_Field_EvalGrad/vulkan")->Arg(65536)->Iterations(1)->UseRealTime();
BENCHMARK(BM_Field_ParamGrad_cpu)->Name("BM_Field_ParamGrad/cpu")->Arg(256)->Arg(2048)->UseRealTime();
BENCHMARK(BM_Field_ParamGrad_eigen)->Name("BM_Field_ParamGrad/cpu-eigen")->Arg(256)->Arg(2048)->UseRealTime();
BENCHMARK(BM_Project_reference)->Name("BM_Project/reference")->Arg(1)->Arg(64)->Iterations(3)->UseRealTime();
BENCHMARK(BM_Project_reference)->Name("BM_Project/reference")->Arg(1024)->Arg(8192)->Arg(65536)->Iterations(1)->UseRealTime();
BENCHMARK(BM_Project_cpu)->Name("BM_Project/cpu")->Arg(1)->Arg(64)->Arg(1024)->Arg(8192);
BENCHMARK(BM_Project_cpu)->Name("BM_Project/cpu")->Arg(65536)->Iterations(1)->UseRealTime();
BENCHMARK(BM_Project_vulkan)->Name("BM_Project/vulkan")->Arg(1)->Arg(64)->Arg(1024)->Arg(8192)->Arg(65536)->Iterations(1)->UseRealTime();

// The Vulkan device is opened before the run so the JSON context names it.
int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  vulkan();
  benchmark::AddCustomContext("cpu_kernel", nrmf::mlp::tiled_kernel_isa());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
