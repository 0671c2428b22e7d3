// RotationPrior's whitening (rotation_prior.hpp): W_j = L_j^-1 for C_j = L_j L_j^T.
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
  whiten = w;
  return true;
}

}  // namespace nrmf
