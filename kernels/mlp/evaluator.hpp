// One interface for every backend that evaluates a field network (DESIGN §5): the plain
// reference (double loops, the oracle), the fast CPU path (register-tiled loops; Eigen GEMM for
// training; OpenMP), Vulkan.
#pragma once

#include <memory>

#include "kernels/mlp/field_net.hpp"

namespace nrmf::mlp {

class FieldEvaluator {
 public:
  virtual ~FieldEvaluator() = default;
  virtual const char* name() const = 0;
  // x: batch rows of spec.input_size() raw (un-normalised) features; f: batch values.
  virtual void forward(const float* x, int batch, float* f) = 0;
  // Also df/dx in x's layout.
  virtual void forward_grad(const float* x, int batch, float* f, float* dfdx) = 0;
  // Training: f, and grad (param_count) += sum_i dl_df[i] * d f_i / d params.
  virtual void backward_params(const float* x, int batch, const float* dl_df, float* f, float* grad) = 0;
};

// Evaluators read net.params at every call, so they follow a net that is being trained.
std::unique_ptr<FieldEvaluator> make_reference_evaluator(const FieldNet& net);
// The fast CPU path: register-tiled values and input gradients (tiled.cpp); parameter gradients
// through the Eigen path (fast.cpp), which is also available on its own.
std::unique_ptr<FieldEvaluator> make_fast_evaluator(const FieldNet& net);
std::unique_ptr<FieldEvaluator> make_eigen_evaluator(const FieldNet& net);

// One sample entirely in double with explicit parameters (the finite-difference oracle);
// dfdx (input_size) and dfdp (param_count, accumulated) may be null.
double reference_value(const FieldNet& net, const double* params, const double* x, double* dfdx, double* dfdp);

}  // namespace nrmf::mlp
