// A procedural walk on the canonical body: a motion the demo and tests can make without data.
#pragma once

#include "host/motion/motion.hpp"

namespace nrmf {

// `frames` frames at 30 fps of a steady walk along +Z (about 1.1 m/s, 1.1 s gait cycle).
Motion synthetic_walk(int frames);

}  // namespace nrmf
