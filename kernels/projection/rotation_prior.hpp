// The rotation prior of the rotations positions cannot see (a Gaussian per joint's local
// rotation, issue 14 item 6): its parameters and whitening. The fibre prior fit uses it
// (fibre_prior_fit.hpp); host/fields/rotation_prior estimates it and keeps it in the model file.
#pragma once

#include <Eigen/Core>
#include <array>

#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf {

// A Gaussian over each joint's local rotation, r_j = Log(mean_j^-1 q_j) with covariance C_j,
// estimated from the training data (host/fields/rotation_prior). The data's twists lie within
// about 10 deg of the mean (shoulders 25) and the knees' and CMU elbows' within a fraction of a
// degree: hinges, which is what lets the prior set the twist of the bone above them.
struct RotationPrior {
  std::array<Quatd, kCanonicalJoints> mean{};
  std::array<Eigen::Matrix3d, kCanonicalJoints> covariance{};
  std::array<Eigen::Matrix3d, kCanonicalJoints> whiten{};  // W_j^T W_j = C_j^-1 (update_whitening)
  bool empty() const { return whiten[1].isZero(); }
  // False when a covariance is not positive definite (then the prior stays empty).
  bool update_whitening();
};

}  // namespace nrmf
