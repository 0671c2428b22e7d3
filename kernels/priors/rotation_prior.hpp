// The rotation prior of the rotations positions cannot see (a Gaussian per joint's local
// rotation): its parameters and whitening. The fibre prior fit uses it
// (fibre_prior_fit.hpp); host/priors/rotation_prior estimates it and keeps it in the model file.
#pragma once

#include <Eigen/Core>
#include <array>

#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf {

// A Gaussian over each joint's local rotation, r_j = Log(mean_j^-1 q_j) with covariance C_j,
// estimated from the training data (host/priors/rotation_prior). The data's twists lie within
// about 10 deg of the mean (shoulders 25) and the knees' and CMU elbows' within a fraction of a
// degree: hinges, which is what lets the prior set the twist of the bone above them.
struct RotationPrior {
  // Eigen leaves a fixed-size matrix uninitialised even under {}: without this, empty() read
  // garbage and a model with no rotation prior could save one.
  RotationPrior() {
    for (auto& c : covariance) c.setZero();
    for (auto& w : whiten) w.setZero();
  }
  std::array<Quatd, kCanonicalJoints> mean{};
  std::array<Eigen::Matrix3d, kCanonicalJoints> covariance{};
  std::array<Eigen::Matrix3d, kCanonicalJoints> whiten{};  // W_j^T W_j = C_j^-1 (update_whitening)
  // Optional: the covariance of all 21 joints' r_j stacked (63 x 63, its 3 x 3 diagonal blocks the
  // per-joint ones), so that the rotations positions see inform those they do not (how an arm's
  // twist goes with its swing). Empty: the joints are independent.
  Eigen::MatrixXd joint_covariance;
  Eigen::MatrixXd joint_whiten;     // W^T W = joint_covariance^-1, lower triangular
  Eigen::MatrixXd joint_precision;  // joint_covariance^-1
  bool empty() const { return whiten[1].isZero(); }
  bool joint() const { return joint_whiten.size() > 0; }
  // False when a covariance is not positive definite (then the prior stays empty).
  bool update_whitening();
};

// The prior's negative log-density up to a constant, 1/2 e^T C^-1 e over the stacked
// e_j = Log(mean_j^-1 q_j) of one frame (q: its 22 local rotations, joint 0 not modelled), and,
// when J_cost_delta is set, its gradient in right perturbations of each q_j (22, joint 0 zero).
double rotation_prior_cost(const RotationPrior& p, const Quatd* q, Eigen::Vector3d* J_cost_delta);

// A draw from the prior: q_j = mean_j Exp(e_j) with e = L z, C = L L^T (the joint covariance when
// the prior has one), for z the 63 given standard normal numbers. q: 22 rotations, joint 0 untouched.
void sample_rotation_prior(const RotationPrior& p, const Eigen::VectorXd& z, Quatd* q);

}  // namespace nrmf
