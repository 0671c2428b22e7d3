// The test-time optimisation's variables, their gradient and Adam on them (DESIGN §8): root
// translations and bone lengths (Euclidean), every local rotation (joint 0: the root orientation)
// on the manifold, stepped by right-plus updates in the body-frame tangent.
#pragma once

#include <vector>

#include "host/motion/motion.hpp"

namespace nrmf::tto {

struct Variables {
  Skeleton base;  // topology and rest directions; lengths come from `bone`
  int frames = 0;
  std::vector<Eigen::Vector3d> root;  // frames
  std::vector<Quatd> rot;             // frames x 22
  std::vector<double> bone;           // 22 bone lengths
  // The bone lengths of the body the priors over windows of joints see (the training subjects',
  // scaled to this body: docs/method.md "The training body"); empty: `bone`. Fixed in a task.
  std::vector<double> prior_bone;
  Skeleton skeleton() const { return base.with_bone_lengths(bone); }
  Skeleton prior_skeleton() const { return base.with_bone_lengths(prior_bone.empty() ? bone : prior_bone); }
};

// The joints (frames x 22) of the rotations and roots on prior_skeleton().
std::vector<Eigen::Vector3d> prior_positions(const Variables& v);

// The motion the variables describe (its skeleton carries the optimised bone lengths).
Motion to_motion(const Variables& v, double fps);

struct Gradient {
  std::vector<Eigen::Vector3d> root, rot;  // frames; frames x 22
  std::vector<double> bone;                // 22
  explicit Gradient(const Variables& v);
  void clear();
};

struct AdamRates {
  double rotation = 0.01, root = 0.004, bone = 0.001;
  // kappa >= 0: each coordinate's Adam denominator gains kappa times the RMS of all moving
  // coordinates of its kind (root or rotation), and the step is scaled by 1 + kappa. Plain Adam
  // (0) turns small, noisy gradients into full-size steps; in-betweening measured that as
  // high-frequency content the motion does not have (NPSS).
  double shared_scale = 0.0;
};

class Adam {
 public:
  explicit Adam(const Variables& v);
  // frozen: per frame, true to leave it; empty: none. freeze_bones keeps the lengths.
  void step(Variables& v, const Gradient& g, const AdamRates& r, const std::vector<bool>& frozen = {}, bool freeze_bones = false);

 private:
  std::vector<Eigen::Vector3d> m_root_, v_root_, m_rot_, v_rot_;
  std::vector<double> m_bone_, v_bone_;
  std::vector<std::pair<double, double>> sums_;  // per frame: root and rotation second moments
  int t_ = 0;
};

}  // namespace nrmf::tto
