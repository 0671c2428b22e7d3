// The instruction sets the register-tiled kernel is built for and the run-time choice among them
//: the portable build carries avx512, avx2 (+FMA) and generic variants of
// evaluator_tiled.cpp; an NRMF_NATIVE build carries one, for the build machine.
#pragma once

#include <memory>

#include "kernels/mlp/evaluator.hpp"

namespace nrmf::mlp {

// The variant make_fast_evaluator uses on this CPU: "avx512", "avx2", "generic" or "native".
const char* tiled_kernel_isa();

// out = W in, or out = W^T in when transposed, on that variant's register tiles: W row-major
// M x K; in and out hold one row per feature (K rows for W in, M for W^T in) of S samples, rows
// `stride` floats apart, stride a multiple of kProductAlign and >= S. The lanes past S are read
// and written. The window prior's basis products (priors/window_prior_evaluator.cpp).
constexpr int kProductAlign = 16;
void dense_products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed);

}  // namespace nrmf::mlp
