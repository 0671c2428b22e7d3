// The window prior's canonical frames and its cost (window_prior.hpp): all windows' residuals as
// the columns of one matrix, so the two products with the basis are matrix products.
#include "kernels/priors/window_prior.hpp"

#include <cmath>

namespace nrmf {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;

Eigen::Matrix3d heading_turn(const Vector3d& hips) {
  const double a = std::atan2(hips.z(), hips.x()), c = std::cos(a), sn = std::sin(a);
  Eigen::Matrix3d R;
  R << c, 0, sn, 0, 1, 0, -sn, 0, c;
  return R;
}

std::vector<WindowFrame> window_frames(const WindowPrior& prior, const Vector3d* p, int T, int stride) {
  if (prior.empty()) return {};
  return window_frames(prior.length, prior.joints, p, T, stride);
}

std::vector<WindowFrame> window_frames(int L, int J, const Vector3d* p, int T, int stride) {
  std::vector<WindowFrame> out;
  if (L < 1 || T < L || stride < 1) return out;
  std::vector<int> starts;
  for (int s = 0; s + L <= T; s += stride) starts.push_back(s);
  if (starts.back() + L < T) starts.push_back(T - L);
  for (int s : starts) {
    WindowFrame f;
    f.start = s;
    Vector3d hips = Vector3d::Zero();
    for (int l = 0; l < L; ++l) {
      const Vector3d* q = p + size_t(s + l) * J;
      for (int i = 0; i < J; ++i) f.centre += q[i];
      hips += q[1] - q[2];
    }
    f.centre /= double(L * J);
    f.turn = heading_turn(hips);
    out.push_back(f);
  }
  return out;
}

Eigen::VectorXd window_coordinates(const WindowPrior& prior, const WindowFrame& f, const Vector3d* p) {
  const int L = prior.length, J = prior.joints;
  Eigen::VectorXd z(prior.dimension());
  for (int l = 0; l < L; ++l)
    for (int i = 0; i < J; ++i) z.segment<3>(3 * (l * J + i)) = f.turn * (p[size_t(f.start + l) * J + i] - f.centre);
  return z;
}

double window_prior_cost(const WindowPrior& prior, const std::vector<WindowFrame>& windows, const Vector3d* p, Vector3d* J_cost_p) {
  if (prior.empty() || windows.empty()) return 0;
  const int L = prior.length, J = prior.joints, n = int(windows.size());
  MatrixXd r(prior.dimension(), n);
  for (int w = 0; w < n; ++w) r.col(w) = window_coordinates(prior, windows[size_t(w)], p) - prior.mean;
  // With c = U^T r: r^T C^-1 r = sum c_k^2 / v_k + (|r|^2 - |c|^2) / s2, and C^-1 r = U (c / v - c / s2) + r / s2.
  const MatrixXd c = prior.basis.transpose() * r;
  const double inv_s2 = 1.0 / prior.residual_variance;
  const Eigen::ArrayXd weight = prior.variance.array().inverse() - inv_s2;
  const double cost = 0.5 * ((c.array().square().colwise() * weight).sum() + r.squaredNorm() * inv_s2);
  if (!J_cost_p) return cost;
  const MatrixXd g = prior.basis * (c.array().colwise() * weight).matrix() + r * inv_s2;
  for (int w = 0; w < n; ++w) {
    const WindowFrame& f = windows[size_t(w)];
    for (int l = 0; l < L; ++l)
      for (int i = 0; i < J; ++i) J_cost_p[size_t(f.start + l) * J + i] += f.turn.transpose() * g.col(w).segment<3>(3 * (l * J + i));
  }
  return cost;
}

std::vector<Vector3d> window_prior_filter(const WindowPrior& prior, const std::vector<Vector3d>& y, const std::vector<Vector3d>& framing,
                                          int T, double noise_var) {
  const std::vector<WindowFrame> windows = window_frames(prior, framing.data(), T, 1);
  if (windows.empty()) return y;
  // C (C + s I)^-1 shrinks each principal direction by v / (v + s) and the rest by s2 / (s2 + s).
  const Eigen::ArrayXd gain = prior.variance.array() / (prior.variance.array() + noise_var);
  const double rest = prior.residual_variance / (prior.residual_variance + noise_var);
  return average_windows(
      prior, windows,
      [&](size_t k) -> Eigen::VectorXd {
        const Eigen::VectorXd r = window_coordinates(prior, windows[k], y.data()) - prior.mean;
        const Eigen::VectorXd c = prior.basis.transpose() * r;
        return prior.mean + prior.basis * (c.array() * (gain - rest)).matrix() + rest * r;
      },
      y, T);
}

std::vector<Vector3d> average_windows(const WindowPrior& prior, const std::vector<WindowFrame>& windows,
                                      const std::function<Eigen::VectorXd(size_t)>& z, const std::vector<Vector3d>& y, int T) {
  const int L = prior.length, J = prior.joints;
  std::vector<Vector3d> sum(y.size(), Vector3d::Zero());
  std::vector<int> count(size_t(T), 0);
  for (size_t k = 0; k < windows.size(); ++k) {
    const WindowFrame& f = windows[k];
    const Eigen::VectorXd zk = z(k);
    for (int l = 0; l < L; ++l) {
      ++count[size_t(f.start + l)];
      for (int i = 0; i < J; ++i) sum[size_t(f.start + l) * J + i] += f.turn.transpose() * zk.segment<3>(3 * (l * J + i)) + f.centre;
    }
  }
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < J; ++i)
      sum[size_t(t) * J + i] = count[size_t(t)] ? Vector3d(sum[size_t(t) * J + i] / double(count[size_t(t)])) : y[size_t(t) * J + i];
  return sum;
}

}  // namespace nrmf
