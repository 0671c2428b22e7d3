// In-betweening (DESIGN §1 tasks): frames [start, end) of a motion are unknown. The
// baseline is SLERP of local rotations and LERP of the root between the last known frame before
// the gap and the first after it; NRMF refines that start with the pose, velocity and acceleration
// priors and position smoothness, the known frames held fixed (Adam on the manifold).
#pragma once

#include <functional>

#include "host/model/model.hpp"
#include "host/motion/motion.hpp"
#include "host/tto/prior.hpp"
#include "host/tto/task_result.hpp"

namespace nrmf::tto {

// The prior defaults of in-betweening: no rotation prior and no window prior (the window prior
// moved NPSS but not L2P), windows every 2 frames re-taken every 30 iterations (results/inbetween/tuning.md).
PriorOptions inbetween_prior_defaults();

// Each default's sweep: results/inbetween/tuning.md.
struct InbetweenOptions {
  PriorOptions priors = inbetween_prior_defaults();
  double w_smooth = 8.0;
  int iterations = 180;                         // keeps the 45-frame gap under 0.5 s; 150-200 within noise
  double lr_rotation = 0.005, lr_root = 0.002;  // Adam's rates (rad, m per step)
  double shared_scale = 0.3;                    // AdamRates::shared_scale: plain Adam's noisy steps raised NPSS
  int context = 10;                             // known frames on each side that take part in the priors
  // Start from a projected RMF-Integrator rollout out of the last known state, blended into the
  // SLERP towards the target by a smoothstep over the gap (measured worse than SLERP alone).
  bool rollout_start = false;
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
