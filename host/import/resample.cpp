// SLERP/LERP resampling at exact output times t0 + k/fps (DESIGN §3).
#include "host/import/resample.hpp"

#include <cmath>

#include "kernels/error.hpp"

namespace nrmf {

Resampled resample(const std::vector<double>& times, const std::vector<Eigen::Vector3d>& root, const std::vector<Quatd>& local, int J,
                   double fps) {
  Resampled r;
  const int n = int(times.size());
  if (n == 0) return r;
  for (int i = 1; i < n; ++i)
    if (!(times[i] > times[i - 1])) throw Error("resample: sample times must increase");
  // A tolerance of a microsecond keeps 120 -> 30 fps hitting every fourth sample exactly.
  const double span = times[n - 1] - times[0];
  const int out_n = int(std::floor(span * fps + 1e-6)) + 1;
  int lo = 0;
  for (int k = 0; k < out_n; ++k) {
    const double t = times[0] + k / fps;
    while (lo + 1 < n && times[lo + 1] <= t + 1e-6) ++lo;
    double w = 0;
    if (lo + 1 < n && std::abs(times[lo] - t) > 1e-6) w = (t - times[lo]) / (times[lo + 1] - times[lo]);
    r.times.push_back(t);
    r.lower.push_back(lo);
    r.weight.push_back(w);
    const int hi = w > 0 ? lo + 1 : lo;
    r.root.push_back((1 - w) * root[lo] + w * root[hi]);
    for (int j = 0; j < J; ++j)
      r.local.push_back(w > 0 ? so3::slerp(local[size_t(lo) * J + j], local[size_t(hi) * J + j], w) : local[size_t(lo) * J + j]);
  }
  return r;
}

}  // namespace nrmf
