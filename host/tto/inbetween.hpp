// In-betweening (issue 5, DESIGN §1 tasks): frames [start, end) of a motion are unknown. The
// baseline is SLERP of local rotations and LERP of the root between the last known frame before
// the gap and the first after it; NRMF refines that start with the pose, velocity and acceleration
// priors and position smoothness, the known frames held fixed (Adam on the manifold).
#pragma once

#include <functional>

#include "host/fields/model.hpp"
#include "host/motion/motion.hpp"
#include "host/tto/library_fill.hpp"
#include "host/tto/priors.hpp"
#include "host/tto/task_result.hpp"
#include "kernels/projection/field_set.hpp"

namespace nrmf::tto {

struct InbetweenOptions {
  double w_pose = 0.05, w_velocity = 0.05, w_acceleration = 0.05, w_smooth = 8.0;
  int iterations = 180;  // swept on the validation split with shared_scale (150, 180, 200); 180 keeps the 45-frame gap under 0.5 s
  double lr_rotation = 0.005, lr_root = 0.002;
  double shared_scale = 0.3;  // AdamRates::shared_scale, swept on the validation split
  int context = 10;           // known frames on each side that take part in the priors
  Priors priors;              // the learned priors in the energy (none: smoothness alone)
  // Issue 14 item 5: start from a projected RMF-Integrator rollout out of the last known state
  // (its pose and velocity), blended into the SLERP towards the target by a smoothstep over the
  // gap, instead of from the SLERP alone (the root stays LERP/SLERP: the fields model joints).
  bool rollout_start = false;
  // The model's window prior (Model::window_prior, `--priors window`) on the windows that hold gap
  // frames, every window_stride frames: w_window sum 1/2 (z - mean)^T C^-1 (z - mean), a learned
  // motion model for the fill where smoothness knows only straight lines. Each window's canonical
  // frame is taken again from the fill every window_reframe iterations. Off by default: on the 24
  // validation windows at gap 30, 1e-5, 1e-4, 1e-3 gave L2P 0.3304, 0.3299, 0.3252 (0.3261 without)
  // and L2Q 0.579, 0.591, 0.607 (0.577): NPSS fell (0.0255 to 0.0243) but L2P did not move, and the
  // rotations positions do not see drifted. Larger weights saturate (0.01 to 1 the same).
  double w_window = 0.0;
  int window_stride = 2, window_reframe = 30;
  // Motion matching (`--priors library`; host/fields/motion_library, library_fill.hpp): every gap
  // joint is also pulled to library_fill's position from the library_k nearest windows (kernel
  // spread library_spread, base tension library_tension), w_library / 2 |p - fill|^2. The library
  // is the model's (Model::motion_library, its training trials) unless the caller gives one; a
  // model without one leaves the term off. On the 24 validation windows with the training set,
  // gap 30, plain distances and k nearest averaged: w_library 3, 10, 30 gave L2P 0.2343, 0.2337,
  // 0.2341; k 4, 8, 16 gave 0.2397, 0.2337, 0.2481. Whitened components and kernel weights
  // (spread 0.4 of 64, chosen in experiments/gap_priors.py for both the same-dataset and the
  // other-datasets library): 0.2010 over a LERP base. The base through the last two context frames
  // (velocity known) instead of LERP, chosen on the other datasets' library (motion from
  // elsewhere): tension 0, 0.003, 0.01, 0.03 gave L2P 0.2870, 0.2808, 0.2738, 0.2706 at gap 30
  // (LERP 0.3002), 0.0374, 0.0375, 0.0377, 0.0381 at gap 5 (LERP 0.0554, no library 0.0438). With
  // the search of motion_library.hpp, w_library 3, 10, 30 gave 0.2628, 0.2637, 0.2640 there.
  const MotionLibrary* library = nullptr;
  int library_k = 64;
  double library_spread = 0.4;
  double w_library = 10;
  double library_tension = 0.03;
  std::function<void(int done, int total)> progress;  // called after every iteration when set
};

// Throws nrmf::Error unless 1 <= start < end <= frames - 1 (a known frame on each side).
void check_gap(const Motion& m, int start, int end);
Motion slerp_inbetween(const Motion& m, int start, int end);
// Holds the last known frame through the gap (the zero-velocity baseline).
Motion hold_inbetween(const Motion& m, int start, int end);
// The rollout start of InbetweenOptions::rollout_start (needs two known frames before the gap).
Motion rollout_inbetween(const FieldSet& fields, const Motion& m, int start, int end);
// The filled motion with the optimisation's energies and convergence (one stage).
TaskResult nrmf_inbetween(const Model& model, const FieldSet& fields, const Motion& m, int start, int end, const InbetweenOptions& o);

}  // namespace nrmf::tto
