// `nrmf benchmark denoise` (docs/benchmarks.md): the denoising tables on AMASS clips — windows of
// each clip, one noise draw per window, every row on the same draws; MPJPE (mm), Vtx (mm, with a
// body model), Acc Err (m/s^2) pooled over windows, and per-window rows.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "host/benchmark/amass_clips.hpp"
#include "host/benchmark/benchmark_output.hpp"
#include "host/import/smpl_model.hpp"
#include "host/model/model.hpp"
#include "host/motion/motion_noise.hpp"
#include "host/tto/denoise.hpp"
#include "kernels/mlp/field_set.hpp"

namespace nrmf::benchmark {

struct DenoiseProtocol {
  std::string name = "nrmf";  // "nrmf": 90-frame windows; "humor": HuMoR's 60 and its three excluded HumanEva clips
  int window = 90;
  bool humor_exclusions = false;
};
DenoiseProtocol denoise_protocol(const std::string& name);  // throws nrmf::Error on another name
// HumanEva S1 Box_1, Box_3 and Gestures_1 (HuMoR's AMASS_EVAL_BLACKLIST) by the file's path.
bool humor_excluded(const AmassFile& file);

struct DenoiseBenchmarkOptions {
  DenoiseProtocol protocol;
  NoiseSpec noise;
  uint64_t seed = 1;                // window w's noise: seed * 1000003 + w
  int max_windows = 0;              // 0: every window; else at most this many, dealt round-robin over the clips
  bool ablations = false;           // every prior left out of the default and every prior alone
  const SmplModel* body = nullptr;  // Vtx with it (the clip's betas shape both meshes)
  tto::DenoiseOptions denoise;      // the default row's options (its priors are the default set)
};

// A window of a clip: frames [start, start + length) at 30 fps.
struct BenchmarkWindow {
  size_t clip = 0;
  int start = 0;
  Motion truth;
};
// The protocol's non-overlapping windows of the clips (shorter clips give none), at most `cap`
// (0: all) dealt round-robin over the clips, in clip then start order.
std::vector<BenchmarkWindow> denoise_windows(const std::vector<AmassClip>& clips, int window, int cap);

struct BenchmarkScore {
  double mpjpe_mm = 0, vtx_mm = -1, acc_err = 0, seconds = 0;  // vtx_mm < 0: no mesh (no body, or a joints-only row)
};
struct BenchmarkRow {
  std::string method, priors;  // priors: the --priors list ("" for the baselines)
  BenchmarkScore mean;
  std::vector<BenchmarkScore> windows;
};
struct DenoiseBenchmark {
  std::vector<BenchmarkWindow> windows;
  std::vector<BenchmarkRow> rows;
  double best_sigma = 0;  // the Gaussian smoothing's, chosen on these windows by MPJPE
};

// A window's truth, computed once for every row: its joints and, with a body, its shape and mesh.
struct WindowTruth {
  std::vector<Eigen::Vector3d> joints, vertices;
  SmplShape shape;
};
WindowTruth window_truth(const BenchmarkWindow& w, const AmassClip& clip, const SmplModel* body);
// Scores of a prediction against the window's truth (Vtx when a body and a predicted motion are given).
BenchmarkScore score_window(const std::vector<Eigen::Vector3d>& pred, const Motion* pred_motion, const BenchmarkWindow& w,
                            const WindowTruth& truth, const SmplModel* body);

// windows: denoise_windows(clips, o.protocol.window, o.max_windows), which the caller may count first.
DenoiseBenchmark run_denoise_benchmark(const Model& model, const FieldSet& fields, const std::vector<AmassClip>& clips,
                                       std::vector<BenchmarkWindow> windows, const DenoiseBenchmarkOptions& o,
                                       const std::function<void(int done, int total)>& progress = {});

// summary.md (the table, the protocol, what differs from the paper's), metrics.csv (one row per
// method) and windows.csv (one row per window and method: clip, start, scores).
BenchmarkFiles denoise_benchmark_files(const DenoiseBenchmark& b, const std::vector<AmassClip>& clips, const DenoiseBenchmarkOptions& o,
                                       const std::string& command);

}  // namespace nrmf::benchmark
