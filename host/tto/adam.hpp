// Adam on the TTO variables (DESIGN §8): Euclidean for root translations and bone lengths, on the
// manifold for rotations (the step is a right-plus update in the body-frame tangent). Frames can
// be frozen (in-betweening keeps the known frames).
#pragma once

#include <vector>

#include "host/tto/energies.hpp"

namespace nrmf::tto {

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
