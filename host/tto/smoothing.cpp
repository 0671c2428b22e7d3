// Gaussian smoothing over time, per joint and coordinate.
#include "host/tto/smoothing.hpp"

#include <algorithm>
#include <cmath>

namespace nrmf::tto {

std::vector<Eigen::Vector3d> gaussian_smooth(const std::vector<Eigen::Vector3d>& x, int T, int J, double sigma) {
  if (sigma <= 0) return x;
  const int r = int(std::ceil(3 * sigma));
  std::vector<Eigen::Vector3d> out(x.size(), Eigen::Vector3d::Zero());
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < J; ++j) {
      double ws = 0;
      Eigen::Vector3d acc = Eigen::Vector3d::Zero();
      for (int k = -r; k <= r; ++k) {
        const int u = std::clamp(t + k, 0, T - 1);
        const double w = std::exp(-0.5 * k * k / (sigma * sigma));
        acc += w * x[size_t(u) * J + j];
        ws += w;
      }
      out[size_t(t) * J + j] = acc / ws;
    }
  return out;
}

}  // namespace nrmf::tto
