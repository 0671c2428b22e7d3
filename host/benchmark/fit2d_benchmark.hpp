// `nrmf benchmark fit2d` (docs/benchmarks.md "3DPW"): every person track of the 3DPW sequences
// cut into 90-frame windows, fitted from its COCO-18 keypoints with the sequence's moving camera,
// scored as the video-refinement papers score 3DPW (pelvis-aligned MPJPE and PA-MPJPE on 14 LSP
// joints, MPVPE, Acc Err in mm/frame^2) plus the root's translation error.
#pragma once

#include <functional>
#include <random>
#include <string>
#include <vector>

#include "host/benchmark/benchmark_output.hpp"
#include "host/benchmark/threedpw.hpp"
#include "host/model/model.hpp"
#include "host/tto/fit2d.hpp"
#include "kernels/mlp/field_set.hpp"

namespace nrmf::benchmark {

// The 14 LSP joints (right ankle, knee, hip, left hip, knee, ankle, right wrist, elbow, shoulder,
// left shoulder, elbow, wrist, neck, head) among the canonical joints.
const std::array<int, 14>& lsp_joints();

// The synthetic per-frame 3-D estimate of results/fit2d (no --init): the truth plus N(0, 5 cm) on
// every joint coordinate and N(0, 10 cm) along the frame's viewing axis, drawn per frame (depth
// first, then x, y, z of each joint) from rng.
std::vector<Eigen::Vector3d> synthetic_estimate(const std::vector<Eigen::Vector3d>& truth, const std::vector<Camera>& cameras,
                                                std::mt19937_64& rng);

// A window of a person track: frames [start, start + length); frames before `scored_from` were
// scored by the previous window (the last window of a track reaches back to keep its length).
struct Fit2dWindow {
  size_t sequence = 0, person = 0;
  int start = 0, length = 0, scored_from = 0;
};
std::vector<Fit2dWindow> fit2d_windows(int frames, int length);

struct Fit2dBenchmarkOptions {
  int window = 90;
  int max_windows = 0;  // 0: all; else at most this many, round-robin over the tracks
  bool ablations = false;
  uint64_t seed = 1;      // window w's synthetic estimate: seed * 1000003 + w
  std::string init_dir;   // per-track estimates (SEQUENCE_PERSON.npz: poses, betas, trans in camera coordinates); "" for the synthetic one
  tto::Fit2dOptions fit;  // the NRMF row's
};

struct Fit2dScore {
  double mpjpe = 0, pa_mpjpe = 0, mpvpe = -1, accel_err = 0, trans = 0;  // mm, mm, mm (-1: none), mm/frame^2, mm
  double seconds = 0;
  size_t frames = 0, accel_frames = 0;
};
struct Fit2dRow {
  std::string method, priors;
  Fit2dScore sum;  // sums over frames (divide by frames)
  std::vector<Fit2dScore> windows;
  Fit2dScore mean() const;
};
struct Fit2dBenchmark {
  std::vector<std::string> sequences;
  std::vector<Fit2dWindow> windows;
  std::vector<Fit2dRow> rows;
  size_t tracks = 0, valid_frames = 0;
};

Fit2dBenchmark run_fit2d_benchmark(const Model& model, const FieldSet& fields, const SmplModel& body, const std::vector<std::string>& files,
                                   const Fit2dBenchmarkOptions& o, const std::function<void(int done, int total)>& progress = {});

BenchmarkFiles fit2d_benchmark_files(const Fit2dBenchmark& b, const Fit2dBenchmarkOptions& o, const std::string& command);

}  // namespace nrmf::benchmark
