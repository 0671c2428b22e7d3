// What every experiment program shares: where the data is and where its results go.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "host/dataset/dataset.hpp"
#include "host/fields/scoring.hpp"
#include "host/report/motion_metrics.hpp"
#include "kernels/so3/so3.hpp"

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

// The same windows as motions (their rotations are the ground truth of the rotation metrics).
inline std::vector<Motion> validation_motions(const std::vector<Trial>& trials, int frames, int max) {
  std::vector<Motion> out;
  for (const auto& t : trials) {
    if (!t.validation || t.imported.motion.frames < frames || int(out.size()) >= max) continue;
    Motion m = t.imported.motion;
    m.frames = frames;
    m.root.resize(size_t(frames));
    m.local.resize(size_t(frames) * m.joints());
    out.push_back(std::move(m));
  }
  return out;
}

// Issue 14 item 6: per joint, the mean over frames of the geodesic angle (degrees, full angle)
// between the predicted and the true global rotations G_j = G_parent R_j.
inline std::vector<double> global_rotation_error_deg(const Motion& pred, const Motion& gt) {
  const int J = gt.joints(), T = gt.frames;
  std::vector<Quatd> gp(size_t(T) * J), gg(gp.size());
  std::vector<Eigen::Vector3d> P(gp.size());
  forward_kinematics(pred.skeleton, T, pred.root.data(), pred.local.data(), P.data(), gp.data());
  forward_kinematics(gt.skeleton, T, gt.root.data(), gt.local.data(), P.data(), gg.data());
  std::vector<double> e(size_t(J), 0.0);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < J; ++j) e[size_t(j)] += 2 * so3::geodesic_distance(gp[size_t(t) * J + j], gg[size_t(t) * J + j]) * 180 / M_PI / T;
  return e;
}

// The joints with a child (their global rotation is seen through the child's position) and the
// leaves (head, wrists, feet: only the prior sets them).
inline bool has_child(const Skeleton& s, int j) {
  for (int c = 0; c < s.size(); ++c)
    if (s.parents[c] == j) return true;
  return false;
}

// Mean pose-field value over a motion's frames.
inline double mean_pose_f(const Model& model, const FieldSet& fields, const Motion& m) {
  const FrameScores s = score_motion(model, fields, m);
  double f = 0;
  for (float v : s.pose) f += v;
  return s.pose.empty() ? 0.0 : f / double(s.pose.size());
}

}  // namespace nrmf::experiments
