// Estimation and file I/O of the rotation prior (host/priors/rotation_prior.hpp): the chordal mean
// (the top eigenvector of sum q q^T, sign-free) and the tangent covariance about it.
#include "host/priors/rotation_prior.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "kernels/error.hpp"

namespace nrmf {

namespace {

constexpr int JM = kModelledJoints;

Quatd state_rotation(const StateSet& s, long row, int m) {
  const double* q = &s.theta[(size_t(row) * JM + size_t(m)) * 4];
  return Quatd{q[0], q[1], q[2], q[3]};
}

}  // namespace

RotationPrior estimate_rotation_prior(const StateSet& s, double correlation, double floor_rad) {
  if (s.rows == 0) throw Error("rotation prior: the data holds no training states");
  RotationPrior p;
  for (int m = 0; m < JM; ++m) {
    Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
    for (long r = 0; r < s.rows; ++r) {
      const Quatd q = state_rotation(s, r, m);
      const Eigen::Vector4d v(q.w, q.x, q.y, q.z);
      M += v * v.transpose();
    }
    const Eigen::Vector4d top = Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(M).eigenvectors().col(3);
    p.mean[size_t(m + 1)] = so3::canonical_hemisphere(Quatd{top[0], top[1], top[2], top[3]}.normalized());
  }
  // One covariance of all joints' Log(mean^-1 q) stacked: its diagonal blocks are the per-joint
  // covariances, the blocks between joints (scaled by the correlation) the joint one's.
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(3 * JM, 3 * JM);
  Eigen::VectorXd e(3 * JM);
  for (long r = 0; r < s.rows; ++r) {
    for (int m = 0; m < JM; ++m) e.segment<3>(3 * m) = so3::minus(state_rotation(s, r, m), p.mean[size_t(m + 1)]);
    C.selfadjointView<Eigen::Lower>().rankUpdate(e);
  }
  C = C.selfadjointView<Eigen::Lower>();
  C /= double(s.rows);
  const double floor2 = floor_rad * floor_rad;
  for (int m = 0; m < JM; ++m) p.covariance[size_t(m + 1)] = C.block<3, 3>(3 * m, 3 * m) + floor2 * Eigen::Matrix3d::Identity();
  if (correlation > 0) {
    for (int a = 0; a < JM; ++a)
      for (int b = 0; b < JM; ++b)
        if (a != b) C.block<3, 3>(3 * a, 3 * b) *= correlation;
    p.joint_covariance = C + floor2 * Eigen::MatrixXd::Identity(3 * JM, 3 * JM);
  }
  if (!p.update_whitening()) throw Error("rotation prior: a covariance is not positive definite");
  return p;
}

void write_rotation_prior(h5::File& h, const RotationPrior& p) {
  std::vector<double> mean, cov;
  for (int j = 1; j < kCanonicalJoints; ++j) {
    const Quatd& q = p.mean[size_t(j)];
    mean.insert(mean.end(), {q.w, q.x, q.y, q.z});
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) cov.push_back(p.covariance[size_t(j)](a, b));
  }
  h.create_group("/rotation_prior");
  h.write("/rotation_prior/mean", mean, {JM, 4});
  h.write("/rotation_prior/covariance", cov, {JM, 3, 3});
  if (p.joint_covariance.size() > 0) {
    const Eigen::MatrixXd& C = p.joint_covariance;
    h.write("/rotation_prior/joint_covariance", std::vector<double>(C.data(), C.data() + C.size()), {3 * JM, 3 * JM});
  }
}

RotationPrior read_rotation_prior(const h5::File& h, const std::string& what) {
  std::vector<long> shape;
  const auto mean = h.read_doubles("/rotation_prior/mean", &shape);
  if (shape != std::vector<long>{JM, 4}) throw Error(what + ": /rotation_prior/mean must be 21 x 4");
  const auto cov = h.read_doubles("/rotation_prior/covariance", &shape);
  if (shape != std::vector<long>{JM, 3, 3}) throw Error(what + ": /rotation_prior/covariance must be 21 x 3 x 3");
  RotationPrior p;
  for (int m = 0; m < JM; ++m) {
    const double* q = &mean[size_t(m) * 4];
    const Quatd mq{q[0], q[1], q[2], q[3]};
    const double n = std::sqrt(mq.dot(mq));
    if (!std::isfinite(n) || std::abs(n - 1) > 1e-6) throw Error(what + ": /rotation_prior/mean holds a quaternion that is not unit");
    p.mean[size_t(m + 1)] = mq;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) p.covariance[size_t(m + 1)](a, b) = cov[size_t(m) * 9 + size_t(a) * 3 + size_t(b)];
    if (!p.covariance[size_t(m + 1)].isApprox(p.covariance[size_t(m + 1)].transpose()))
      throw Error(what + ": /rotation_prior/covariance is not symmetric");
  }
  if (h.exists("/rotation_prior/joint_covariance")) {
    const auto jc = h.read_doubles("/rotation_prior/joint_covariance", &shape);
    if (shape != std::vector<long>{3 * JM, 3 * JM}) throw Error(what + ": /rotation_prior/joint_covariance must be 63 x 63");
    p.joint_covariance = Eigen::Map<const Eigen::MatrixXd>(jc.data(), 3 * JM, 3 * JM);
    if (!p.joint_covariance.isApprox(p.joint_covariance.transpose()))
      throw Error(what + ": /rotation_prior/joint_covariance is not symmetric");
  }
  if (!p.update_whitening()) throw Error(what + ": /rotation_prior/covariance is not positive definite");
  return p;
}

}  // namespace nrmf
