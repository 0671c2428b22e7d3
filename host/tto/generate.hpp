// Generation (issue 5, DESIGN §1 tasks): motions rolled out by the RMF-Integrator from random
// states. A start pose is random rotations projected onto the pose field's zero-level set, its
// velocity a random small velocity projected onto the velocity field's; the root stays where it
// starts (the fields model the 21 non-root joints only).
#pragma once

#include <cstdint>

#include "host/fields/model.hpp"
#include "host/motion/integrator.hpp"
#include "host/motion/motion.hpp"

namespace nrmf::tto {

struct GenerateOptions {
  double start_angle = 0.3;       // rad, per-joint angle of the random start rotations
  double start_speed = 1.0;       // rad/s, per-joint random start velocity
  bool project = true;            // false: the integrator without projection (a baseline)
  IntegratorOptions integrator;
};

Motion generate_motion(const Model& model, int frames, uint64_t seed, const GenerateOptions& o);

}  // namespace nrmf::tto
