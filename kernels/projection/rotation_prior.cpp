// RotationPrior's whitening (rotation_prior.hpp): W_j = L_j^-1 for C_j = L_j L_j^T, and the same
// for the joint covariance.
#include "kernels/projection/rotation_prior.hpp"

#include <Eigen/Cholesky>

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

}  // namespace nrmf
