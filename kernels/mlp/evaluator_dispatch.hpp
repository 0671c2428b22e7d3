// The instruction sets the register-tiled kernel is built for and the run-time choice among them
// (issue 17 item 7): the portable build carries avx512, avx2 (+FMA) and generic variants of
// evaluator_tiled.cpp; an NRMF_NATIVE build carries one, for the build machine.
#pragma once

#include <memory>

#include "kernels/mlp/evaluator.hpp"

namespace nrmf::mlp {

// The variant make_fast_evaluator uses on this CPU: "avx512", "avx2", "generic" or "native".
const char* tiled_kernel_isa();

}  // namespace nrmf::mlp
