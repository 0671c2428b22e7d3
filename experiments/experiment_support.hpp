// What every experiment program shares: where the data is and where its results go.
#pragma once

#include <cstdlib>
#include <string>
#include <vector>

#include "host/report/motion_metrics.hpp"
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

using report::acc_error;
using report::mpjpe_mm;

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
