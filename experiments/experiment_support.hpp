// What every experiment program shares: where the data is and where its results go.
#pragma once

#include <cstdlib>
#include <string>
#include <vector>

#include "host/dataset/dataset.hpp"

namespace nrmf::experiments {

// argv[index] when given, else $NRMF_DATA, else the build-time default beside the repository.
inline std::string data_dir_arg(int argc, char** argv, int index) {
  if (argc > index) return argv[index];
  const char* env = std::getenv("NRMF_DATA");
  return env && *env ? env : NRMF_DEFAULT_DATA;
}

inline std::string arg_or(int argc, char** argv, int index, const std::string& fallback) {
  return argc > index ? argv[index] : fallback;
}

// Mean per-joint position error in millimetres (DESIGN §6 MPJPE, global coordinates).
inline double mpjpe_mm(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]).norm();
  return 1000 * s / double(a.size());
}

// Mean over frames and joints of |a_pred - a_gt| with a = (x_{t+1} - 2 x_t + x_{t-1}) fps^2 (m/s^2).
inline double acc_error(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b, int frames, int joints, double fps = 30.0) {
  double s = 0;
  long n = 0;
  for (int t = 1; t + 1 < frames; ++t)
    for (int j = 0; j < joints; ++j) {
      auto acc = [&](const std::vector<Eigen::Vector3d>& x) {
        return Eigen::Vector3d((x[size_t(t + 1) * joints + j] - 2 * x[size_t(t) * joints + j] + x[size_t(t - 1) * joints + j]) * fps * fps);
      };
      s += (acc(a) - acc(b)).norm();
      ++n;
    }
  return n ? s / double(n) : 0.0;
}

// Ground-truth joint positions (frames x 22) of the first `frames` frames of every validation
// trial that long, at most `max` of them: the windows the task experiments use.
inline std::vector<std::vector<Eigen::Vector3d>> validation_windows(const std::vector<Trial>& trials, int frames, int max) {
  std::vector<std::vector<Eigen::Vector3d>> out;
  for (const auto& t : trials) {
    if (!t.validation || t.imported.motion.frames < frames || int(out.size()) >= max) continue;
    const auto P = t.imported.motion.joint_positions();
    out.emplace_back(P.begin(), P.begin() + long(frames) * t.imported.motion.joints());
  }
  return out;
}

}  // namespace nrmf::experiments
