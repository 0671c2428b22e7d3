// WindowPriorEvaluator (window_prior_evaluator.hpp): window_prior_cost's two basis products in
// float on buffers that live as long as the task.
#include "kernels/projection/window_prior_evaluator.hpp"

namespace nrmf {

WindowPriorEvaluator::WindowPriorEvaluator(const WindowPrior& prior)
    : length_(prior.length),
      joints_(prior.joints),
      basis_(prior.basis.cast<float>()),
      mean_(prior.mean.cast<float>()),
      weight_((prior.variance.array().inverse() - 1.0 / prior.residual_variance).cast<float>()),
      inv_s2_(prior.empty() ? 0.0f : float(1.0 / prior.residual_variance)) {}

double WindowPriorEvaluator::cost(const std::vector<WindowFrame>& windows, const Eigen::Vector3d* p, double w, Eigen::Vector3d* J_cost_p) {
  if (length_ == 0 || windows.empty() || w == 0) return 0;
  const int L = length_, J = joints_, n = int(windows.size());
  r_.resize(mean_.size(), n);
  for (int k = 0; k < n; ++k) {
    const WindowFrame& f = windows[size_t(k)];
    for (int l = 0; l < L; ++l)
      for (int i = 0; i < J; ++i)
        r_.col(k).segment<3>(3 * (l * J + i)) = (f.turn * (p[size_t(f.start + l) * J + i] - f.centre)).cast<float>();
    r_.col(k) -= mean_;
  }
  // The same identities as window_prior_cost: c = U^T r, C^-1 r = U (weight c) + r / s2.
  c_.noalias() = basis_.transpose() * r_;
  double cost = 0;
  for (int k = 0; k < n; ++k)
    cost += double((c_.col(k).array().square() * weight_).sum()) + double(r_.col(k).squaredNorm()) * inv_s2_;
  if (J_cost_p) {
    c_.array().colwise() *= weight_;
    g_ = r_ * inv_s2_;
    g_.noalias() += basis_ * c_;
    for (int k = 0; k < n; ++k) {
      const WindowFrame& f = windows[size_t(k)];
      const Eigen::Matrix3d back = w * f.turn.transpose();
      for (int l = 0; l < L; ++l)
        for (int i = 0; i < J; ++i)
          J_cost_p[size_t(f.start + l) * J + i] += back * g_.col(k).segment<3>(3 * (l * J + i)).cast<double>();
    }
  }
  return 0.5 * w * cost;
}

}  // namespace nrmf
