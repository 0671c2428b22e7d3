// Denoising score matching for a distance field (docs/method.md "Trajectory fields"): with
// phi = D f^2 / 2, the loss |grad_x phi - delta|^2 / (D sigma^2) of a noisy row asks the gradient
// of phi to point back along the noise delta to the clean sample. Its parameter gradient (a
// double backward) is the central difference of two parameter-gradient passes.
#pragma once

#include <vector>

#include "kernels/mlp/evaluator.hpp"

namespace nrmf {

class ScoreMatching {
 public:
  // Rows of x (raw features, D each) with their displacements delta from the clean samples and
  // the noise's RMS sigma: the loss summed over the rows, and the shifted rows x +- h v for the
  // gradient of `scale` times it (v the loss's gradient in grad phi, times scale), with
  // h = step sigma sqrt(D) / |v|: an O(h^2) error a thousandth of the gradient at step 1e-2.
  double prepare(mlp::FieldEvaluator& eval, const float* x, const float* delta, const float* sigma, int rows, int D, double scale,
                 double step);
  // grad += the parameter gradient over rows [a, a + count) of the last prepare.
  void add_gradient(mlp::FieldEvaluator& eval, int a, int count, float* grad);

 private:
  int rows_ = 0, D_ = 0;
  std::vector<float> dfdx_, xp_, xm_, fp_, fm_, sp_, sm_;
};

}  // namespace nrmf
