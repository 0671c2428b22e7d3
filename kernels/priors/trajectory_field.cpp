// The trajectory field's inputs and its energy on a motion (trajectory_field.hpp).
#include "kernels/priors/trajectory_field.hpp"

#include "kernels/error.hpp"

namespace nrmf {

mlp::FieldNetSpec trajectory_field_spec(int length, const std::vector<int>& parents) {
  mlp::FieldNetSpec s;
  s.joints = int(parents.size());
  s.parents = parents;
  s.in_dim = 3 * length;
  // A joint's second of motion needs a wider encoding than one rotation: 16 numbers from 64
  // hidden units, where the per-frame fields use 8 from 16.
  s.enc_hidden = 64;
  s.enc_out = 16;
  s.dec_hidden = {256, 256, 128};
  return s;
}

std::vector<WindowFrame> trajectory_windows(const TrajectoryField& field, const Eigen::Vector3d* p, int T, int stride) {
  if (field.empty()) return {};
  return window_frames(field.length, field.joints(), p, T, stride);
}

void trajectory_features(int length, int joints, const WindowFrame& f, const Eigen::Vector3d* p, float* x) {
  for (int l = 0; l < length; ++l)
    for (int j = 0; j < joints; ++j) {
      const Eigen::Vector3d z = f.turn * (p[size_t(f.start + l) * joints + j] - f.centre);
      float* o = x + size_t(j) * 3 * length + 3 * l;
      o[0] = float(z.x()), o[1] = float(z.y()), o[2] = float(z.z());
    }
}

TrajectoryFieldEvaluator::TrajectoryFieldEvaluator(const TrajectoryField& field, mlp::FieldEvaluator* eval)
    : length_(field.length), joints_(field.empty() ? 0 : field.joints()), eval_(eval) {
  if (!field.empty() && !eval_) throw Error("trajectory field: no evaluator");
}

double TrajectoryFieldEvaluator::cost(const std::vector<WindowFrame>& windows, const Eigen::Vector3d* p, double w,
                                      Eigen::Vector3d* J_cost_p) {
  f_.clear();
  if (length_ == 0 || windows.empty() || w == 0) return 0;
  const int n = int(windows.size()), L = length_, J = joints_, D = 3 * L * J;
  x_.resize(size_t(n) * D);
  f_.resize(size_t(n));
  for (int k = 0; k < n; ++k) trajectory_features(L, J, windows[size_t(k)], p, &x_[size_t(k) * D]);
  if (J_cost_p) {
    dfdx_.resize(x_.size());
    eval_->forward_grad(x_.data(), n, f_.data(), dfdx_.data());
  } else {
    eval_->forward(x_.data(), n, f_.data());
  }
  double cost = 0;
  for (int k = 0; k < n; ++k) cost += 0.5 * w * D * double(f_[size_t(k)]) * f_[size_t(k)];
  if (!J_cost_p) return cost;
  for (int k = 0; k < n; ++k) {
    const WindowFrame& f = windows[size_t(k)];
    const double s = w * D * f_[size_t(k)];
    const Eigen::Matrix3d back = s * f.turn.transpose();
    const float* g = &dfdx_[size_t(k) * D];
    for (int l = 0; l < L; ++l)
      for (int j = 0; j < J; ++j) {
        const float* gj = g + size_t(j) * 3 * L + 3 * l;
        J_cost_p[size_t(f.start + l) * J + j] += back * Eigen::Vector3d(gj[0], gj[1], gj[2]);
      }
  }
  return cost;
}

}  // namespace nrmf
