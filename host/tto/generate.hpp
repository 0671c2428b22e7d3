// Generation (issue 5, DESIGN §1 tasks): motions rolled out by the RMF-Integrator from random
// states. A start pose is random rotations projected onto the pose field's zero-level set, its
// velocity a random small velocity projected onto the velocity field's; the root stays where it
// starts (the fields model the 21 non-root joints only).
#pragma once

#include <cstdint>

#include "host/fields/model.hpp"
#include "kernels/projection/rmf_integrator.hpp"
#include "host/motion/motion.hpp"

namespace nrmf::tto {

struct GenerateOptions {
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
  // The rollout's per-step pose projection moves alpha * f per iteration; the integrator's default
  // (1) snaps each step back hard enough to make joint accelerations 2.6x the data's. Swept on
  // the validation split (results/generate/): 1, 0.3, 0.25, 0.2 gave 11.3, 5.1, 4.5, 3.7 m/s^2
  // against the data's 4.3, with FID 2.37, 2.28, 2.26, 2.25.
  IntegratorOptions integrator = [] {
    IntegratorOptions io;
    io.projection.alpha = 0.25;
    return io;
  }();
};

// The model gives the skeleton; the fields are its fields on some backend. Throws nrmf::Error when
// a given start state does not hold 21 rotations and 21 velocities.
Motion generate_motion(const Model& model, const FieldSet& fields, int frames, uint64_t seed, const GenerateOptions& o);
// The start state of frame t (0 <= t < frames - 1) of a motion, as GenerateOptions takes it.
void start_from_frame(const Motion& m, int t, GenerateOptions& o);

}  // namespace nrmf::tto
