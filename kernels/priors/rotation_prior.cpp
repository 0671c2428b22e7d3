// RotationPrior's whitening (rotation_prior.hpp): W_j = L_j^-1 for C_j = L_j L_j^T, and the same
// for the joint covariance; the prior's cost and its gradient on the group.
#include "kernels/priors/rotation_prior.hpp"

#include <Eigen/Cholesky>

#include "kernels/so3/so3.hpp"

namespace nrmf {

bool RotationPrior::update_whitening() {
  std::array<Eigen::Matrix3d, kCanonicalJoints> w{};
  for (int j = 1; j < kCanonicalJoints; ++j) {
    Eigen::LLT<Eigen::Matrix3d> c(covariance[size_t(j)]);
    if (c.info() != Eigen::Success || !covariance[size_t(j)].allFinite()) return false;
    // C = L L^T, so C^-1 = L^-T L^-1 and W = L^-1.
    w[size_t(j)] = c.matrixL().solve(Eigen::Matrix3d::Identity());
  }
  Eigen::MatrixXd wj;
  if (joint_covariance.size() > 0) {
    const long n = 3 * (kCanonicalJoints - 1);
    if (joint_covariance.rows() != n || joint_covariance.cols() != n || !joint_covariance.allFinite()) return false;
    Eigen::LLT<Eigen::MatrixXd> c(joint_covariance);
    if (c.info() != Eigen::Success) return false;
    wj = c.matrixL().solve(Eigen::MatrixXd::Identity(n, n));
  }
  whiten = w;
  joint_whiten = wj;
  joint_precision = wj.transpose() * wj;
  return true;
}

double rotation_prior_cost(const RotationPrior& p, const Quatd* q, Eigen::Vector3d* J_cost_delta) {
  constexpr int JM = kCanonicalJoints - 1;
  Eigen::VectorXd e(3 * JM), Pe(3 * JM);
  for (int m = 0; m < JM; ++m) e.segment<3>(3 * m) = so3::minus(q[m + 1], p.mean[size_t(m + 1)]);
  if (p.joint())
    Pe.noalias() = p.joint_precision * e;
  else
    for (int m = 0; m < JM; ++m) {
      const Eigen::Matrix3d& W = p.whiten[size_t(m + 1)];
      Pe.segment<3>(3 * m) = W.transpose() * (W * e.segment<3>(3 * m));
    }
  if (J_cost_delta) {
    // e_j moves by Jr^-1(e_j) d when q_j turns by Exp(d) on the right.
    J_cost_delta[0].setZero();
    for (int m = 0; m < JM; ++m)
      J_cost_delta[m + 1] = so3::right_jacobian_inverse(Eigen::Vector3d(e.segment<3>(3 * m))).transpose() * Pe.segment<3>(3 * m);
  }
  return 0.5 * e.dot(Pe);
}

void sample_rotation_prior(const RotationPrior& p, const Eigen::VectorXd& z, Quatd* q) {
  constexpr int JM = kCanonicalJoints - 1;
  // W = L^-1 is lower triangular, so e = L z solves W e = z.
  Eigen::VectorXd e(3 * JM);
  if (p.joint())
    e = p.joint_whiten.triangularView<Eigen::Lower>().solve(z);
  else
    for (int m = 0; m < JM; ++m)
      e.segment<3>(3 * m) = p.whiten[size_t(m + 1)].triangularView<Eigen::Lower>().solve(Eigen::Vector3d(z.segment<3>(3 * m)));
  for (int m = 0; m < JM; ++m) q[m + 1] = so3::plus(p.mean[size_t(m + 1)], Eigen::Vector3d(e.segment<3>(3 * m)));
}

}  // namespace nrmf
