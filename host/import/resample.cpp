// SLERP/LERP resampling at exact output times t0 + k/fps (DESIGN §3).
#include "host/import/resample.hpp"

#include <algorithm>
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

int resample_joints(std::vector<Eigen::Vector3d>& joints, std::vector<double>& weights, int frames, int J, double from_fps, double to_fps) {
  if (!(from_fps > 0) || !(to_fps > 0)) throw Error("resample: frame rates must be positive");
  if (frames < 1 || from_fps == to_fps) return frames;
  // Enough frames to cover the whole span (the last one clamped to the last sample), so a clip
  // taken there and back keeps its length.
  const double span = (frames - 1) / from_fps;
  const int out = int(std::ceil(span * to_fps - 1e-6)) + 1;
  std::vector<Eigen::Vector3d> x(size_t(out) * J);
  std::vector<double> w(weights.empty() ? 0 : size_t(out) * J);
  for (int k = 0; k < out; ++k) {
    const double s = std::min(k / to_fps * from_fps, double(frames - 1));
    const int lo = std::min(int(std::floor(s + 1e-9)), frames - 1), hi = std::min(lo + 1, frames - 1);
    const double a = std::clamp(s - lo, 0.0, 1.0);
    for (int j = 0; j < J; ++j) {
      const size_t i = size_t(k) * J + j, l = size_t(lo) * J + j, h = size_t(hi) * J + j;
      // An exact hit takes its sample alone, so a hidden neighbour's NaN does not leak in.
      x[i] = a < 1e-9 ? joints[l] : Eigen::Vector3d((1 - a) * joints[l] + a * joints[h]);
      if (!w.empty()) w[i] = a < 1e-9 ? weights[l] : std::min(weights[l], weights[h]);
    }
  }
  joints = std::move(x);
  if (!weights.empty()) weights = std::move(w);
  return out;
}

std::vector<Eigen::Vector3d> resample_joints(std::vector<Eigen::Vector3d> joints, int frames, int J, double from_fps, double to_fps,
                                             int frames_out) {
  if (joints.empty()) return joints;  // nothing given (no --truth)
  std::vector<double> none;
  resample_joints(joints, none, frames, J, from_fps, to_fps);
  if (frames_out >= 0) joints.resize(size_t(frames_out) * J);
  return joints;
}

}  // namespace nrmf
