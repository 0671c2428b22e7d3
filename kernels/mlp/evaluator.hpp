// One interface for every backend that evaluates a field network (DESIGN §5): the plain
// reference (evaluator_reference.cpp, the oracle), the Eigen path (evaluator_eigen.cpp), the
// register-tiled fast path (evaluator_tiled.cpp) and Vulkan (vulkan/evaluator_vulkan.cpp).
#pragma once

#include <memory>
#include <vector>

#include "kernels/mlp/field_kind.hpp"
#include "kernels/mlp/field_net.hpp"
#include "kernels/mlp/projection_options.hpp"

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

  // RMF-Grad (kernels/projection/rmf_grad.hpp has the semantics). The default runs the loop on
  // the CPU around forward_grad (rmf_grad.cpp); a device backend runs the whole loop on the device.
  virtual std::vector<ProjectionResult> project_poses(Quatd* theta, int batch, const ProjectionOptions& o);
  virtual std::vector<ProjectionResult> project_motion(FieldKind kind, const Quatd* theta, const Eigen::Vector3d* omega, Eigen::Vector3d* v,
                                                       int batch, double fps, const ProjectionOptions& o);
};

// Evaluators read net.params at every call, so they follow a net that is being trained.
std::unique_ptr<FieldEvaluator> make_reference_evaluator(const FieldNet& net);
// The fast CPU path: register-tiled values and input gradients (evaluator_tiled.cpp); parameter
// gradients through the Eigen path (evaluator_eigen.cpp), which is also available on its own.
std::unique_ptr<FieldEvaluator> make_fast_evaluator(const FieldNet& net);
std::unique_ptr<FieldEvaluator> make_eigen_evaluator(const FieldNet& net);

// One sample entirely in double with explicit parameters (the finite-difference oracle);
// dfdx (input_size) and dfdp (param_count, accumulated) may be null.
double reference_value(const FieldNet& net, const double* params, const double* x, double* dfdx, double* dfdp);

}  // namespace nrmf::mlp
