// The priors' weights and settings every task's options share (prior.hpp): one weight per prior
// and the few numbers each prior's own hooks need; the tasks set their own defaults.
#pragma once

#include "host/priors/motion_library.hpp"
#include "host/tto/prior_energies.hpp"
#include "host/tto/priors.hpp"
#include "kernels/projection/metric_projection.hpp"

namespace nrmf::tto {

// One weight per prior, shared by every task's options.
struct PriorWeights {
  double pose = 0.05, velocity = 0.05, acceleration = 0.05;
  double rotation = 3e-4;  // the Gaussian's energy per frame, where the joints can move
  double window = 0.1;     // per the task's scale of it (PriorTask::window_weight)
  double library = 10;     // per squared metre of the gap joints' distance to the library's fill
  // Per squared metre of a window's distance by the trajectory field, per window over a frame;
  // denoise's on the disjoint tuning part: 1, 10, 30, 100 gave 14.98, 14.85, 14.89, 14.90 mm.
  double trajectory = 10;
  // Per squared metre of a joint's distance to the window denoiser's output, times (noise /
  // sigma)^2 (the score prior); denoise's on the disjoint tuning part: 0.1, 0.3, 1 gave 14.68,
  // 14.47, 14.90 mm alone.
  double score = 0.3;
};

// The priors' own settings (the sweeps behind each default: results/<task>/tuning.md).
struct PriorOptions {
  Priors use;  // which priors the energy holds (`--priors`)
  // The priors over windows of joints (window, trajectory, score) judge the clip's rotations on the
  // training subjects' bone lengths scaled to the clip (docs/method.md "The training body"), not
  // on the clip's own bones, whose joint conventions they never saw.
  bool training_body = true;
  PriorWeights weights;
  PriorPenalty penalty = PriorPenalty::Linear;  // how the fields' values become energy
  // pose: the field's projection within the position-preserving fibre after the start (0: off,
  // it turned the leaves away), its clip-wide search over angles, and again every fibre_every
  // stage iterations (0: never); then each output pose projected in the joints' metric.
  int fibre_iterations = 0, fibre_grid = 8, fibre_every = 0;
  MetricProjectionOptions metric;
  // rotation: the Gaussian fitted within the fibre after the start, Levenberg-Marquardt steps (far
  // twists take 20-40), Ceres' relative decrease to stop, and a rad/s prior on its velocities.
  int rotation_fit_iterations = 40;
  double rotation_fit_tolerance = 1e-6;
  double rotation_smoothing = 4;
  // window: windows start every window_stride frames; their canonical frames are taken again from
  // the motion every window_reframe iterations (0: at each stage's start only).
  int window_stride = 4, window_reframe = 0;
  // library: the library_k nearest windows, weighed by exp(-(d - d0) / (library_spread d0)),
  // around a base with library_tension on its first differences; `library` replaces the model's.
  const MotionLibrary* library = nullptr;
  // k on the disjoint tuning part (24 windows, gaps 30 / 45 L2P): 8: 0.1788 / 0.2239, 16: 0.1731 /
  // 0.2251, 32: 0.1740 / 0.2301, 64: 0.1738 / 0.2344, 256: 0.1752 / 0.2418. 64 stays: the tuning
  // part shares its subjects with the library, and with a library of other datasets (validation,
  // motion from elsewhere) k = 16 gave 0.2796 at gap 30 against 64's 0.2637.
  int library_k = 64;
  double library_spread = 0.4, library_tension = 0.03;
  double library_reach = 0;  // LibraryFillOptions::reach: 0, no fallback (not tuned yet)
  // trajectory: windows every trajectory_stride frames, reframed as the window prior's; the
  // weight grows geometrically over each stage by trajectory_anneal, ending at its own value (the
  // released code's sigma annealing from 2 to 0.5 is a factor 16 on d^2 / 2 sigma^2).
  int trajectory_stride = 2, trajectory_reframe = 0;
  double trajectory_anneal = 16;
  // score: the denoiser's windows every score_stride frames, its output taken again every
  // score_every iterations, its noise level falling from score_sigma_start to score_sigma_end (m)
  // over each stage.
  // (Denoise on the disjoint tuning part, w 0.3: 0.02 -> 0.005 gave 14.47 mm, 0.01 -> 0.003 14.53,
  // 0.03 -> 0.01 14.60.)
  int score_stride = 2, score_every = 5;
  double score_sigma_start = 0.02, score_sigma_end = 0.005;
};

}  // namespace nrmf::tto
