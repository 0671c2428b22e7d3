// make_fast_evaluator: the register-tiled variant this CPU can run (evaluator_dispatch.hpp).
#include "kernels/mlp/evaluator_dispatch.hpp"

#include <cstdlib>
#include <string_view>

namespace nrmf::mlp {

#ifdef NRMF_TILED_NATIVE
namespace isa_native {
std::unique_ptr<FieldEvaluator> make_tiled_evaluator(const FieldNet& net);
void dense_products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed);
}  // namespace isa_native
const char* tiled_kernel_isa() { return "native"; }
std::unique_ptr<FieldEvaluator> make_fast_evaluator(const FieldNet& net) { return isa_native::make_tiled_evaluator(net); }
void dense_products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed) {
  isa_native::dense_products(W, M, K, in, S, stride, out, transposed);
}
#else
namespace isa_avx512 {
std::unique_ptr<FieldEvaluator> make_tiled_evaluator(const FieldNet& net);
void dense_products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed);
}  // namespace isa_avx512
namespace isa_avx2 {
std::unique_ptr<FieldEvaluator> make_tiled_evaluator(const FieldNet& net);
void dense_products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed);
}  // namespace isa_avx2
namespace isa_generic {
std::unique_ptr<FieldEvaluator> make_tiled_evaluator(const FieldNet& net);
void dense_products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed);
}  // namespace isa_generic

namespace {

// x86-64-v4's and x86-64-v3's defining features (the -march levels the variants are built for).
const char* detect_cpu() {
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512cd"))
    return "avx512";
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi2")) return "avx2";
  return "generic";
}

// NRMF_CPU_KERNEL=avx2|generic runs a narrower variant than the CPU could (to measure the AVX2
// kernel on an AVX-512 machine); a wider one than the CPU has, or another name, is ignored.
const char* detect() {
  const char* cpu = detect_cpu();
  const char* want = std::getenv("NRMF_CPU_KERNEL");
  if (!want) return cpu;
  const std::string_view w = want, c = cpu;
  if (w == "generic") return "generic";
  if (w == "avx2" && c != "generic") return "avx2";
  return cpu;
}

}  // namespace

const char* tiled_kernel_isa() {
  static const char* isa = detect();
  return isa;
}

std::unique_ptr<FieldEvaluator> make_fast_evaluator(const FieldNet& net) {
  const std::string_view isa = tiled_kernel_isa();
  if (isa == "avx512") return isa_avx512::make_tiled_evaluator(net);
  if (isa == "avx2") return isa_avx2::make_tiled_evaluator(net);
  return isa_generic::make_tiled_evaluator(net);
}

void dense_products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed) {
  const std::string_view isa = tiled_kernel_isa();
  if (isa == "avx512") return isa_avx512::dense_products(W, M, K, in, S, stride, out, transposed);
  if (isa == "avx2") return isa_avx2::dense_products(W, M, K, in, S, stride, out, transposed);
  isa_generic::dense_products(W, M, K, in, S, stride, out, transposed);
}
#endif

}  // namespace nrmf::mlp
