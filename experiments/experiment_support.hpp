// What every experiment program shares: where the data is and where its results go.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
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

inline std::string arg_or(int argc, char** argv, int index, const std::string& fallback) { return argc > index ? argv[index] : fallback; }

// key=value arguments from argv[first] on, each applied by the setter of its key; false (after a
// message naming the program and the key) when a key is unknown. The weight searches use these.
inline bool apply_overrides(int argc, char** argv, int first, const char* program,
                            const std::map<std::string, std::function<void(double)>>& setters) {
  for (int i = first; i < argc; ++i) {
    const std::string kv = argv[i];
    const auto eq = kv.find('=');
    const auto it = setters.find(kv.substr(0, eq));
    if (eq == std::string::npos || it == setters.end()) {
      std::fprintf(stderr, "%s: unknown option '%s'\n", program, kv.c_str());
      return false;
    }
    it->second(std::atof(kv.substr(eq + 1).c_str()));
  }
  return true;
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
