// The window prior's cost and gradient (window_prior.hpp) as a task's optimisation calls it every
// iteration: in float, with the basis converted once and the buffers kept between calls, weighted
// and added straight into the caller's gradient. window_prior_cost (double) is its reference.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "kernels/priors/window_prior.hpp"

namespace nrmf {

class WindowPriorEvaluator {
 public:
  explicit WindowPriorEvaluator(const WindowPrior& prior);
  // w times window_prior_cost over the windows, and, when J_cost_p is set, w times its gradient
  // added into J_cost_p (T x joints).
  double cost(const std::vector<WindowFrame>& windows, const Eigen::Vector3d* p, double w, Eigen::Vector3d* J_cost_p);

 private:
  int length_, joints_, dim_, rank_;
  std::vector<float> u_, ut_;  // the basis row-major (dim x rank) and transposed (rank x dim)
  Eigen::VectorXf mean_;
  Eigen::ArrayXf weight_;  // 1 / variance - 1 / residual_variance
  float inv_s2_;
  std::vector<float> r_, c_, g_;  // one row per window: residual, basis coordinates, U (weight c)
  std::vector<double> costs_;
  std::vector<Eigen::Matrix3d> back_;  // w R^T per window
};

}  // namespace nrmf
