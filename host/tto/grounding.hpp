// What makes a generated motion stand on a floor: the torso kept near upright during
// the rollout, and a root trajectory from the feet afterwards (planted feet stay put, the lowest
// foot joint rests on the floor y = 0). The fields model the 21 non-root joints only, so neither
// follows from them.
#pragma once

#include "host/motion/motion.hpp"

namespace nrmf::tto {

struct GroundOptions {
  double foot_height = 0.03;    // m, the lowest foot joint's height (the data's toe joints stand 0.0-0.04 m up)
  double switch_margin = 0.01;  // m, how much lower the other foot must be to take over the stance
  double smooth_sigma = 1.0;    // frames, Gaussian smoothing of the root height (stance switches kink it)
};

// Pelvis to neck, in the world, for the 21 modelled joints' rotations `theta` under a root
// rotation on skeleton s.
Eigen::Vector3d torso_direction(const Skeleton& s, const Quatd& root_rotation, const Quatd* theta);

// Turns spine1, spine2 and spine3 (a third each, in the world) so the torso leans at most
// max_tilt (rad) from +Y. Returns the lean it found.
double keep_upright(const Skeleton& s, const Quatd& root_rotation, Quatd* theta, double max_tilt);

// The supporting leg: when neither leg reaches down to min_ratio of its rest length below the
// pelvis, the longer one's hip and knee turn a step (`rate` of the way) towards straight. Returns
// the longer leg's ratio before the step.
double keep_standing(const Skeleton& s, const Quatd& root_rotation, Quatd* theta, double min_ratio, double rate);

// Replaces m.root: per frame, the stance foot (the lower of the two, with hysteresis) keeps its
// floor position from the frame before, and the lowest foot joint sits at o.foot_height.
void ground_on_floor(Motion& m, const GroundOptions& o = {});

}  // namespace nrmf::tto
