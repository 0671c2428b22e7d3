// `nrmf benchmark inbetween` (docs/benchmarks.md "LaFAN1"): the test actor's 65-frame windows, the
// official baselines and NRMF in-betweened on the canonical body and put back on LaFAN1's rig, all
// scored by the official L2Q / L2P / NPSS (lafan1_protocol.hpp) per gap.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "host/benchmark/benchmark_output.hpp"
#include "host/benchmark/lafan1_protocol.hpp"
#include "host/import/import.hpp"
#include "host/model/model.hpp"
#include "host/tto/inbetween.hpp"
#include "kernels/mlp/field_set.hpp"

namespace nrmf::benchmark {

// The official split and windows (evaluate.py).
struct Lafan1Protocol {
  std::vector<std::string> train_subjects = {"subject1", "subject2", "subject3", "subject4"};
  std::string test_subject = "subject5";
  int window = 65, offset = 40, n_past = 10;
  std::vector<int> gaps = {5, 15, 30, 45};
};

// Throws nrmf::Error on a gap that leaves no room for the context and the future frames.
void check_protocol(const Lafan1Protocol& p);

// A test file: its rig, the official reading of it and its canonical import.
struct Lafan1Clip {
  Lafan1File file;
  bvh::File bvh;
  Lafan1Anim anim;
  Motion motion;  // the canonical import (30 fps), frame k at source frame k + first_frame
  Imported rig;   // the import's profile and alignment only (its motion is `motion`), start time 0
  int first_frame = 0;
};
// Reads and imports one file through the joint map (LaFAN1's: maps/lafan1.json).
Lafan1Clip read_lafan1_clip(const Lafan1File& file, const SourceProfile& map);

// A canonical in-between of a window (its n_past + gap + 1 frames, keyframe last) on the clip's
// own rig, its gap frames turned into the window's frame as the truth is, each joint's sign
// continued from the last context frame.
Transition on_lafan1_rig(const Lafan1Clip& clip, const Lafan1Window& w, const Motion& result, int n_past, int gap);
// The canonical frames of a window's n_past + gap + 1 frames; throws when the import lacks them.
Motion canonical_window(const Lafan1Clip& clip, const Lafan1Window& w, int n_past, int gap);

struct InbetweenBenchmarkOptions {
  Lafan1Protocol protocol;
  int max_windows = 0;                     // 0: every window; else at most this many, round-robin over the files
  bool ablations = false;                  // each prior out of the default and each alone
  tto::InbetweenOptions inbetween;         // the NRMF row's (its priors: nrmf inbetween's defaults)
  const MotionLibrary* library = nullptr;  // set: a row with it as the motion library (the training actors')
};

struct InbetweenWindowScore {
  double l2q = 0, l2p = 0, seconds = 0;
};
struct InbetweenRow {
  std::string method, priors;                              // priors: "" for the baselines
  std::vector<TransitionScore> gaps;                       // per protocol gap
  std::vector<double> seconds;                             // per gap: mean seconds per window
  std::vector<std::vector<InbetweenWindowScore>> windows;  // per gap, per window
};
struct InbetweenWindowRef {
  size_t clip = 0;
  int start = 0;
};
struct InbetweenBenchmark {
  std::vector<InbetweenWindowRef> windows;
  std::vector<InbetweenRow> rows;  // zero-velocity, interpolation, NRMF, no prior, then the ablations
};

// The test windows of the clips (the official starts), at most `cap` (0: all) dealt round-robin.
std::vector<InbetweenWindowRef> lafan1_test_windows(const std::vector<Lafan1Clip>& clips, const Lafan1Protocol& p, int cap);

InbetweenBenchmark run_inbetween_benchmark(const Model& model, const FieldSet& fields, const std::vector<Lafan1Clip>& clips,
                                           const Lafan1Stats& stats, std::vector<InbetweenWindowRef> windows,
                                           const InbetweenBenchmarkOptions& o,
                                           const std::function<void(int done, int total)>& progress = {});

// summary.md (the three official tables with the official baselines' expected values beside ours),
// metrics.csv (gap x method) and windows.csv (file, start, gap, method, l2q, l2p, seconds).
BenchmarkFiles inbetween_benchmark_files(const InbetweenBenchmark& b, const std::vector<Lafan1Clip>& clips, const Lafan1Stats& stats,
                                         const InbetweenBenchmarkOptions& o, const std::string& command);

}  // namespace nrmf::benchmark
