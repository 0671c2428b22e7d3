// Generation (issue 5, DESIGN §1 tasks): motions rolled out by the RMF-Integrator from random
// states. A start pose is a draw of the rotation prior projected onto the pose field's zero-level
// set, its velocity a random small velocity projected onto the velocity field's. The fields model the 21
// non-root joints only, so the rest comes from host/tto/grounding: the torso is kept near upright
// during the rollout and the root follows the planted feet over a floor.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "host/fields/model.hpp"
#include "host/tto/grounding.hpp"
#include "kernels/projection/rmf_integrator.hpp"
#include "host/motion/motion.hpp"

namespace nrmf::tto {

struct GenerateOptions {
  // A random start pose drawn from the model's rotation prior (the training poses' Gaussian, its
  // spread scaled by start_prior_scale) before the projection; false, or a model without a prior:
  // random rotations of start_angle around a standing pose with the arms down. On the validation
  // split (generate_experiment 64) the arms-down start gave FID 1.126 (unprojected rollout 1.101);
  // prior draws scaled 0.3, 0.5, 0.7, 1 gave 0.883 (0.879), 0.900 (0.920), 0.965 (1.009), 1.125
  // (1.153), joint accelerations 76, 84, 96, 103 % of the data's: 0.5 is the best FID at which the
  // projection still improves on the unprojected rollout.
  bool start_from_prior = true;
  double start_prior_scale = 0.5;
  double start_angle = 0.3;  // rad, per-joint angle of the random start rotations
  double start_speed = 1.0;  // rad/s, per-joint random start velocity
  bool project = true;       // false: the integrator without projection (a baseline)
  // A given start state instead of a random one (e.g. a frame of a real motion): the 21 modelled
  // joints' rotations and body-frame velocities (rad/s), and the root's rotation and position,
  // which the rollout holds. Empty: a random plausible start.
  std::vector<Quatd> start_theta;
  std::vector<Eigen::Vector3d> start_omega;
  Quatd start_root_rotation = Quatd::identity();
  Eigen::Vector3d start_root = Eigen::Vector3d(0, 0.95, 0);
  // The fields model the 21 non-root joints only; what keeps a rollout standing (grounding.hpp).
  double max_tilt = 0.35;   // rad (20 deg), the torso's largest lean from upright; <= 0: no limit
  double min_leg = 0.85;    // the supporting leg reaches this share of its length below the pelvis; <= 0: no limit
  double stand_rate = 0.2;  // per step, how far a folded supporting leg turns towards straight
  bool ground = true;       // false: the root held at start_root, as the fields alone would leave it
  GroundOptions ground_options;
  // The rollout stops each joint at the pose set's boundary (IntegratorOptions::
  // stop_at_pose_boundary) with the integrator's full pose step (alpha 1). Without the stop the
  // velocity pushed joints out every step and the projection pulled them back: at alpha 1 joint
  // accelerations were 1.5x the data's, so a gentle step (alpha 0.15-0.17) stood in for it, and
  // from training states they were still 3.3x (12.7 m/s^2). On the validation split
  // (generate_experiment 64, hard-negative model), with the stop, alpha 0.17, 0.5, 0.7, 1 gave
  // joint accelerations from random starts of 32, 75, 75, 78 % of the data's (issue 19's band is
  // 75-125 %), FID 0.665, 0.753, 0.742, 0.726 (unprojected 0.797), and from training states
  // 3.28, 4.89, 5.32, 5.93 m/s^2 (data 3.87) at FID 0.702, 0.736, 0.765, 0.766 (unprojected
  // 0.781). Faster random starts (start_speed 2, 3 at alpha 0.17) raised FID to 1.056, 1.236.
  IntegratorOptions integrator = [] {
    IntegratorOptions io;
    io.stop_at_pose_boundary = true;
    return io;
  }();
};

// The model gives the skeleton; the fields are its fields on some backend. Throws nrmf::Error when
// a given start state does not hold 21 rotations and 21 velocities.
Motion generate_motion(const Model& model, const FieldSet& fields, int frames, uint64_t seed, const GenerateOptions& o);
// `nrmf generate`'s K motions (the CLI's and the Python module's): motion k has the seed
// seed * 1000003 + k and, with a start motion, continues its frame k (F - 2) / K. progress(k + 1)
// follows each motion when set.
std::vector<Motion> generate_motions(const Model& model, const FieldSet& fields, int frames, int count, uint64_t seed, const Motion* from,
                                     const std::function<void(int done)>& progress = {});
// The start state of frame t (0 <= t < frames - 1) of a motion, as GenerateOptions takes it.
void start_from_frame(const Motion& m, int t, GenerateOptions& o);

}  // namespace nrmf::tto
