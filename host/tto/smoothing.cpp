// Gaussian and Savitzky-Golay smoothing over time, per joint and coordinate.
#include "host/tto/smoothing.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace nrmf::tto {

std::vector<Eigen::Vector3d> gaussian_smooth(const std::vector<Eigen::Vector3d>& x, int T, int J, double sigma) {
  if (sigma <= 0) return x;
  return masked_gaussian_smooth(x, {}, T, J, sigma);
}

std::vector<Eigen::Vector3d> masked_gaussian_smooth(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& vis, int T, int J,
                                                    double sigma) {
  const int r = sigma > 0 ? int(std::ceil(3 * sigma)) : 0;
  std::vector<Eigen::Vector3d> out(x);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < J; ++j) {
      double ws = 0;
      Eigen::Vector3d acc = Eigen::Vector3d::Zero();
      for (int k = -r; k <= r; ++k) {
        const int u = std::clamp(t + k, 0, T - 1);
        const double w = (sigma > 0 ? std::exp(-0.5 * k * k / (sigma * sigma)) : 1.0) * (vis.empty() ? 1.0 : vis[size_t(u) * J + j]);
        acc += w * x[size_t(u) * J + j];
        ws += w;
      }
      if (ws > 0) out[size_t(t) * J + j] = acc / ws;
    }
  return out;
}

std::vector<Eigen::Vector3d> savitzky_golay(const std::vector<Eigen::Vector3d>& x, int T, int J, int half_window, int order) {
  std::vector<Eigen::Vector3d> out(x.size());
  for (int t = 0; t < T; ++t) {
    const int a = std::max(0, t - half_window), b = std::min(T - 1, t + half_window), n = b - a + 1;
    const int degree = std::min(order, n - 1);
    // The fitted value at s = 0 is a fixed linear combination of the window's samples: the first
    // row of the least-squares solve (A^T A)^-1 A^T with A the Vandermonde matrix in s = u - t.
    Eigen::MatrixXd A(n, degree + 1);
    for (int i = 0; i < n; ++i)
      for (int d = 0; d <= degree; ++d) A(i, d) = std::pow(double(a + i - t), d);
    const Eigen::MatrixXd AtA = A.transpose() * A;
    const Eigen::VectorXd w = A * AtA.ldlt().solve(Eigen::VectorXd::Unit(degree + 1, 0));
    for (int j = 0; j < J; ++j) {
      Eigen::Vector3d acc = Eigen::Vector3d::Zero();
      for (int i = 0; i < n; ++i) acc += w[i] * x[size_t(a + i) * J + j];
      out[size_t(t) * J + j] = acc;
    }
  }
  return out;
}

std::vector<Eigen::Vector3d> window_prior_smooth(const WindowPrior& prior, const std::vector<Eigen::Vector3d>& x, int frames,
                                                 double noise_var) {
  return window_prior_filter(prior, x, gaussian_smooth(x, frames, prior.joints, 2.0), frames, noise_var);
}

std::vector<Eigen::Vector3d> window_denoiser_smooth(const WindowDenoiser& d, const WindowPrior& prior,
                                                    const std::vector<Eigen::Vector3d>& x, int frames, double sigma) {
  return window_denoiser_filter(d, prior, x, gaussian_smooth(x, frames, prior.joints, 2.0), frames, sigma, 1);
}

}  // namespace nrmf::tto
