// What every experiment program shares: where the data is and where its results go.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "host/dataset/dataset.hpp"
#include "host/model/scoring.hpp"
#include "host/io/camera.hpp"
#include "host/report/motion_metrics.hpp"
#include "host/tto/prior.hpp"
#include "kernels/so3/so3.hpp"

namespace nrmf::experiments {

// An ablation row's priors as its numbers in results/ were measured, before the rotation prior had
// its own switch: `fields` (a --priors list without "rotation") with the rotation prior riding on
// the pose field and its fit's smoothing over time on the velocity field.
inline void set_ablation(tto::PriorOptions& p, const std::string& fields) {
  p.use = tto::parse_priors(fields);
  if (p.use.has("pose")) p.use = p.use.with("rotation");
  if (!p.use.has("velocity")) p.rotation_smoothing = 0;
}

// Which split an experiment runs on and which held-out part it reports (the keys split=trials|disjoint
// and part=tune|test of every experiment): the trials split has one held-out part, its validation
// trials (Part::Tune); the disjoint split reports on its test part and is tuned on its tune part.
struct Evaluation {
  Split split = Split::Trials;
  Part part = Part::Tune;
};
inline Evaluation& evaluation() {
  static Evaluation e;
  return e;
}
// "validation split", "disjoint split, test part" or "disjoint split, tuning part": summaries' titles.
inline std::string split_label() {
  if (evaluation().split == Split::Trials) return "validation split";
  return std::string("disjoint split, ") + (evaluation().part == Part::Test ? "test part" : "tuning part");
}
// The held-out trials' name in the summaries: "validation", "test-part" or "tune-part".
inline std::string held_out_name() {
  if (evaluation().split == Split::Trials) return "validation";
  return evaluation().part == Part::Test ? "test-part" : "tune-part";
}
// Where a task's defaults were chosen, for its summary: every weight so far on the trials split's
// validation trials (results/<task>/tuning.md); on the disjoint split none was tuned on its test part.
inline std::string tuning_note(const std::string& task) {
  std::string s = "\nWhere the weights were chosen: every default on the validation split (results/" + task + "/tuning.md)";
  if (evaluation().split == Split::Disjoint)
    s += evaluation().part == Part::Test ? "; none on this test part, which no run tunes on"
                                         : "; this tuning part is where the disjoint split's weights are to be chosen";
  return s + ".\n";
}
// The keys to type back for this evaluation ("" for the trials split), for the summaries' commands.
inline std::string split_args() {
  if (evaluation().split == Split::Trials) return "";
  return std::string(" split=disjoint part=") + (evaluation().part == Part::Test ? "test" : "tune");
}
// The model an experiment evaluates: the shipped one on the trials split; on the disjoint split
// the one trained on its train part alone (experiments/disjoint_model.sh), $NRMF_DISJOINT_MODEL or
// build/disjoint/nrmf_disjoint.h5.
inline std::string model_path() {
  if (evaluation().split == Split::Trials) return std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5";
  const char* env = std::getenv("NRMF_DISJOINT_MODEL");
  return env && *env ? env : std::string(NRMF_SOURCE_DIR) + "/build/disjoint/nrmf_disjoint.h5";
}
inline std::vector<Trial> evaluation_trials(const std::string& data) { return import_trials({data}, "", evaluation().split); }

// argv[index] when given, else $NRMF_DATA, else the build-time default beside the repository.
inline std::string data_dir_arg(int argc, char** argv, int index) {
  if (argc > index) return argv[index];
  const char* env = std::getenv("NRMF_DATA");
  return env && *env ? env : NRMF_DEFAULT_DATA;
}

inline std::string arg_or(int argc, char** argv, int index, const std::string& fallback) { return argc > index ? argv[index] : fallback; }

// key=value arguments from argv[first] on, each applied by the setter of its key; false (after a
// message naming the program and the key) when a key is unknown. The weight searches use these.
// split= and part= (evaluation()) are every experiment's.
inline bool apply_overrides(int argc, char** argv, int first, const char* program,
                            const std::map<std::string, std::function<void(double)>>& setters) {
  for (int i = first; i < argc; ++i) {
    const std::string kv = argv[i];
    const auto eq = kv.find('=');
    const std::string key = kv.substr(0, eq), value = eq == std::string::npos ? "" : kv.substr(eq + 1);
    if (key == "split" || key == "part") {
      const bool ok = key == "split" ? (value == "trials" || value == "disjoint") : (value == "tune" || value == "test");
      if (!ok) {
        std::fprintf(stderr, "%s: %s must be %s, found '%s'\n", program, key.c_str(),
                     key == "split" ? "trials or disjoint" : "tune or test", value.c_str());
        return false;
      }
      if (key == "split") evaluation().split = parse_split(value);
      if (key == "part") evaluation().part = value == "test" ? Part::Test : Part::Tune;
      continue;
    }
    const auto it = setters.find(kv.substr(0, eq));
    if (eq == std::string::npos || it == setters.end()) {
      std::fprintf(stderr, "%s: unknown option '%s'\n", program, kv.c_str());
      return false;
    }
    it->second(std::atof(kv.substr(eq + 1).c_str()));
  }
  if (evaluation().split == Split::Trials && evaluation().part == Part::Test) {
    std::fprintf(stderr, "%s: part=test needs split=disjoint (the trials split has one held-out part)\n", program);
    return false;
  }
  return true;
}

// "1,4,7" -> {1, 4, 7} (an experiment's rows=... selection while sweeping).
inline std::set<int> index_list(const char* s) {
  std::set<int> out;
  for (char* end = nullptr;; s = end + 1) {
    out.insert(int(std::strtol(s, &end, 10)));
    if (*end != ',') break;
  }
  return out;
}

using report::acc_error;
using report::mpjpe_mm;

// The held-out trials the task experiments use (evaluation()'s part): those at least `frames` long, dealt round-robin
// over the source folders (cmu/, bandai_namco/, bandai_namco_2/, ...) so that `max` windows sample
// every source instead of the first folder in file order; at most `max` of them.
inline std::vector<const Trial*> validation_trials(const std::vector<Trial>& trials, int frames, int max) {
  std::map<std::string, std::vector<const Trial*>> by_folder;
  for (const auto& t : trials)
    if (t.part == evaluation().part && t.imported.motion.frames >= frames)
      by_folder[std::filesystem::path(t.file).parent_path().string()].push_back(&t);
  std::vector<const Trial*> out;
  for (size_t k = 0; int(out.size()) < max; ++k) {
    bool any = false;
    for (const auto& [folder, list] : by_folder)
      if (k < list.size() && int(out.size()) < max) out.push_back(list[k]), any = true;
    if (!any) break;
  }
  return out;
}

// The window of `frames` frames in the middle of a trial: captures start and end standing, so
// their first seconds favour heavy smoothing over any prior.
inline Motion middle_window(const Motion& full, int frames) {
  const int a = (full.frames - frames) / 2, J = full.joints();
  Motion m = full;
  m.frames = frames;
  m.root.assign(full.root.begin() + a, full.root.begin() + a + frames);
  m.local.assign(full.local.begin() + long(a) * J, full.local.begin() + long(a + frames) * J);
  return m;
}

// The windows the task experiments use, as motions (their rotations are the ground truth of the
// rotation metrics): the middle `frames` frames of each of those trials.
inline std::vector<Motion> validation_motions(const std::vector<Trial>& trials, int frames, int max) {
  std::vector<Motion> out;
  for (const Trial* t : validation_trials(trials, frames, max)) out.push_back(middle_window(t->imported.motion, frames));
  return out;
}

// The same windows as ground-truth joint positions (frames x 22).
inline std::vector<std::vector<Eigen::Vector3d>> validation_windows(const std::vector<Trial>& trials, int frames, int max) {
  std::vector<std::vector<Eigen::Vector3d>> out;
  for (const Motion& m : validation_motions(trials, frames, max)) out.push_back(m.joint_positions());
  return out;
}

// Per joint, the mean over frames of the geodesic angle (degrees, full angle)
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

// The oracle-coverage model (`nrmf train --oracle-coverage`, same networks and
// training as the shipped model, the validation trials' states inside D) bounds what a prior of
// perfect coverage gives the unchanged optimisation. Its rows run when the file exists.
// The trajectory rows of a task whose default trajectory weight is 0 (in-betweening, fit2d): the
// weight denoise uses, unless the run set one.
inline void weigh_trajectory(tto::PriorOptions& p) {
  if (p.weights.trajectory <= 0) p.weights.trajectory = tto::PriorWeights().trajectory;
}

// The trajectory field's mean distance over the windows (every 3 frames) of T frames of joints,
// in metres; 0 when the model has none.
inline double mean_trajectory_f(const Model& model, const FieldSet& fields, const std::vector<Eigen::Vector3d>& p, int T) {
  if (model.trajectory.empty() || !fields.trajectory) return 0;
  const auto windows = trajectory_windows(model.trajectory, p.data(), T, 3);
  if (windows.empty()) return 0;
  TrajectoryFieldEvaluator e(model.trajectory, fields.trajectory.get());
  e.cost(windows, p.data(), 1.0, nullptr);
  double s = 0;
  for (float f : e.distances()) s += f;
  return s / double(windows.size());
}

inline std::string oracle_model_path() {
  const char* env = std::getenv("NRMF_ORACLE_MODEL");
  if (env && *env) return env;
  return std::string(NRMF_SOURCE_DIR) +
         (evaluation().split == Split::Trials ? "/build/oracle/nrmf_oracle.h5" : "/build/disjoint/nrmf_disjoint_oracle.h5");
}
inline bool load_oracle_model(Model& m) {
  const std::string path = oracle_model_path();
  if (!std::filesystem::exists(path)) {
    std::fprintf(stderr, "no oracle-coverage model at %s (experiments/oracle_model.sh makes it): its rows are left out\n", path.c_str());
    return false;
  }
  m = load_model(path);
  return true;
}
inline const char* kOracleCommand =
    "nrmf train --out build/oracle/nrmf_oracle.h5 --samples 300000 --steps 6000 --batch 2048 --seed 0 --oracle-coverage "
    "--task-states build/hard/mined_r1.h5 --task-states build/hard/mined_r2.h5 --task-state-fields velocity,acceleration "
    "(experiments/oracle_model.sh)";

// The one-sentence answer of the oracle rows: how much of the gap between `--priors none` and the
// floor a perfect-coverage prior closes with this optimiser, and so which of the two is the limit.
inline std::string oracle_verdict(const std::string& what, double none, double shipped, double oracle, double floor_gain,
                                  const char* unit) {
  char buf[1024];
  const double gain = none - oracle;
  std::snprintf(buf, sizeof buf,
                "Oracle coverage (%s): with the evaluation windows' own states inside D the unchanged optimisation reaches %.4g %s "
                "against %.4g with the shipped model and %.4g with `--priors none`, a gain of %.4g %s over no prior where the floor "
                "asks %.4g: %s.\n",
                what.c_str(), oracle, unit, shipped, none, gain, unit, floor_gain,
                gain >= floor_gain ? "a prior of perfect coverage would meet it, so the fields' coverage is the limit"
                : oracle >= shipped - 0.02 * std::abs(shipped)
                    ? "even a prior of perfect coverage misses it and gains nothing over the shipped model, so coverage is not the limit: "
                      "the optimiser and the fields' resolution near the data (how the optimisation can use them) are"
                    : "even a prior of perfect coverage misses it, so the optimiser (how it uses the fields) is the limit");
  return buf;
}

// The fit2d experiment's corruption of a window of `frames` x 22 ground-truth joints: a frontal
// camera (f = 1000 px) 6 m along +Z from the window's centre looking back along -Z, keypoints with
// 2 px noise and 10 % dropped, and a per-frame 3-D estimate with 5 cm per-joint jitter and a 10 cm
// per-frame depth error, drawn from rng (experiments/fit2d.cpp, experiments/scene.cpp).
struct Fit2dCorruption {
  Camera cam;
  std::vector<double> keypoints;      // frames x 22 x (u, v, confidence)
  std::vector<Eigen::Vector3d> init;  // frames x 22
};

inline Fit2dCorruption corrupt_for_fit2d(const std::vector<Eigen::Vector3d>& g, int frames, std::mt19937_64& rng) {
  constexpr int J = kCanonicalJoints;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int t = 0; t < frames; ++t) centre += g[size_t(t) * J] / frames;
  Fit2dCorruption c;
  c.cam.R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  c.cam.t = -c.cam.R * Eigen::Vector3d(centre.x(), 1.0, centre.z() + 6.0);
  std::normal_distribution<double> px(0, 2.0), jit(0, 0.05), depth(0, 0.10);
  std::uniform_real_distribution<double> u(0, 1);
  c.init.resize(g.size());
  for (int t = 0; t < frames; ++t) {
    const double dz = depth(rng);
    for (int j = 0; j < J; ++j) {
      const size_t k = size_t(t) * J + j;
      const Eigen::Vector2d uv = c.cam.project(g[k]);
      c.keypoints.insert(c.keypoints.end(), {uv.x() + px(rng), uv.y() + px(rng), u(rng) < 0.1 ? 0.0 : 1.0});
      c.init[k] = g[k] + Eigen::Vector3d(jit(rng), jit(rng), jit(rng) + dz);
    }
  }
  return c;
}

}  // namespace nrmf::experiments
