// Field network throughput: BM_Field_Eval and BM_Field_EvalGrad per backend and batch, on the
// default architecture (pose field: 21 joints x 4 inputs). Items are samples.
// Run: build/bench_fields --benchmark_out=results/bench/fields.json --benchmark_out_format=json
#include <benchmark/benchmark.h>

#include <random>

#include "kernels/mlp/evaluator.hpp"

using namespace nrmf::mlp;

namespace {

FieldNet net() {
  FieldNetSpec s;
  s.parents = modelled_parents();
  return FieldNet::create(s, 1);
}

template <bool Grad>
void run(benchmark::State& state, std::unique_ptr<FieldEvaluator> (*make)(const FieldNet&)) {
  static const FieldNet n = net();
  const int batch = int(state.range(0));
  std::mt19937 rng(1);
  std::normal_distribution<float> g(0, 0.5f);
  std::vector<float> x(size_t(batch) * n.spec.input_size()), f(batch), dx(Grad ? x.size() : 0);
  for (auto& v : x) v = g(rng);
  auto e = make(n);
  for (auto _ : state) {
    if (Grad)
      e->forward_grad(x.data(), batch, f.data(), dx.data());
    else
      e->forward(x.data(), batch, f.data());
    benchmark::DoNotOptimize(f.data());
  }
  state.SetItemsProcessed(state.iterations() * batch);
}

void BM_Field_Eval_reference(benchmark::State& s) { run<false>(s, &make_reference_evaluator); }
void BM_Field_Eval_cpu(benchmark::State& s) { run<false>(s, &make_fast_evaluator); }
void BM_Field_EvalGrad_reference(benchmark::State& s) { run<true>(s, &make_reference_evaluator); }
void BM_Field_EvalGrad_cpu(benchmark::State& s) { run<true>(s, &make_fast_evaluator); }

}  // namespace

BENCHMARK(BM_Field_Eval_reference)->Name("BM_Field_Eval/reference")->Arg(1)->Arg(64)->Arg(1024);
BENCHMARK(BM_Field_Eval_cpu)->Name("BM_Field_Eval/cpu")->Arg(1)->Arg(64)->Arg(1024)->Arg(8192)->Arg(65536);
BENCHMARK(BM_Field_EvalGrad_reference)->Name("BM_Field_EvalGrad/reference")->Arg(1)->Arg(64)->Arg(1024);
BENCHMARK(BM_Field_EvalGrad_cpu)->Name("BM_Field_EvalGrad/cpu")->Arg(1)->Arg(64)->Arg(1024)->Arg(8192)->Arg(65536);

BENCHMARK_MAIN();
