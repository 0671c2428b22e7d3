// Skeleton and forward kinematics: analytic cases and the position Jacobian against central
// finite differences for local rotations, root orientation, root translation and bone lengths.
#include <gtest/gtest.h>

#include <random>

#include "kernels/error.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

std::vector<Quatd> random_pose(std::mt19937& rng, int J, double scale) {
  std::normal_distribution<double> n(0, scale);
  std::vector<Quatd> q(J);
  for (auto& r : q) r = so3::exp_quat(Vector3d(n(rng), n(rng), n(rng)));
  return q;
}

}  // namespace

TEST(Skeleton, CanonicalBodyMatchesDesignTable) {
  const Skeleton& s = canonical_body();
  ASSERT_EQ(s.size(), kCanonicalJoints);
  EXPECT_EQ(s.names[15], "head");
  EXPECT_EQ(s.parents[15], 12);
  EXPECT_EQ(s.parents[21], 19);
  EXPECT_EQ(s.index_of("left_collar"), 13);
  EXPECT_EQ(s.index_of("nope"), -1);
  // T-pose: left arm along +X, legs down, feet forward (+Z).
  EXPECT_GT(s.offsets[s.index_of("left_elbow")].x(), 0.0);
  EXPECT_LT(s.offsets[s.index_of("left_knee")].y(), 0.0);
  EXPECT_GT(s.offsets[s.index_of("left_foot")].z(), 0.0);
  EXPECT_TRUE(s.is_ancestor(0, 21));
  EXPECT_FALSE(s.is_ancestor(1, 21));
}

TEST(Skeleton, ValidateRejectsBadSkeletons) {
  Skeleton s = canonical_body();
  s.parents[3] = 5;
  EXPECT_THROW(s.validate(), Error);
  s = canonical_body();
  s.names[4] = s.names[2];
  EXPECT_THROW(s.validate(), Error);
  s = canonical_body();
  s.offsets[7].x() = std::nan("");
  EXPECT_THROW(s.validate(), Error);
}

TEST(Skeleton, BoneLengthRescaleKeepsDirections) {
  const Skeleton& s = canonical_body();
  std::vector<double> l = s.bone_lengths();
  for (auto& v : l) v *= 1.5;
  const Skeleton t = s.with_bone_lengths(l);
  for (int j = 1; j < s.size(); ++j) EXPECT_LT((t.offsets[j] - 1.5 * s.offsets[j]).norm(), 1e-15);
}

TEST(ForwardKinematics, RestPoseIsSumOfOffsets) {
  const Skeleton& s = canonical_body();
  std::vector<Quatd> R(s.size());
  std::vector<Vector3d> P(s.size());
  const Vector3d root(1, 2, 3);
  forward_kinematics(s, 1, &root, R.data(), P.data());
  for (int j = 0; j < s.size(); ++j) {
    Vector3d expect = root;
    for (int k = j; k > 0; k = s.parents[k]) expect += s.offsets[k];
    EXPECT_LT((P[j] - expect).norm(), 1e-15);
  }
}

TEST(ForwardKinematics, ElbowBendIsAnalytic) {
  // Bending the left elbow by 90 deg about -Z (right-handed) turns the forearm from +X to -Y.
  const Skeleton& s = canonical_body();
  std::vector<Quatd> R(s.size());
  R[s.index_of("left_elbow")] = so3::exp_quat(Vector3d(0, 0, -M_PI / 2));
  std::vector<Vector3d> P(s.size());
  const Vector3d root = Vector3d::Zero();
  forward_kinematics(s, 1, &root, R.data(), P.data());
  const Vector3d fore = P[s.index_of("left_wrist")] - P[s.index_of("left_elbow")];
  EXPECT_NEAR(fore.x(), 0.0, 1e-12);
  EXPECT_NEAR(fore.y(), -0.25, 1e-12);
}

TEST(ForwardKinematics, BatchedEqualsPerFrame) {
  std::mt19937 rng(5);
  const Skeleton& s = canonical_body();
  const int T = 300, J = s.size();
  std::vector<Quatd> R;
  std::vector<Vector3d> root;
  for (int t = 0; t < T; ++t) {
    auto q = random_pose(rng, J, 0.6);
    R.insert(R.end(), q.begin(), q.end());
    root.emplace_back(t * 0.01, 0.9, -t * 0.02);
  }
  std::vector<Vector3d> P(T * J), P1(J);
  std::vector<Quatd> G(T * J), G1(J);
  forward_kinematics(s, T, root.data(), R.data(), P.data(), G.data());
  for (int t = 0; t < T; t += 37) {
    forward_kinematics(s, 1, &root[t], &R[t * J], P1.data(), G1.data());
    for (int j = 0; j < J; ++j) {
      EXPECT_LT((P[t * J + j] - P1[j]).norm(), 1e-14);
      EXPECT_NEAR(so3::geodesic_distance(G[t * J + j], G1[j]), 0.0, 1e-7);
    }
  }
}

TEST(ForwardKinematics, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(6);
  const Skeleton& s = canonical_body();
  const int J = s.size();
  const std::vector<Quatd> R = random_pose(rng, J, 0.8);
  const Vector3d root(0.2, 0.95, -0.3);
  const Eigen::MatrixXd Jac = position_jacobian(s, root, R.data());
  const FkJacobianLayout L{J};
  ASSERT_EQ(Jac.rows(), L.rows());
  ASSERT_EQ(Jac.cols(), L.cols());
  auto positions = [&](const Skeleton& sk, const std::vector<Quatd>& r, const Vector3d& t) {
    std::vector<Vector3d> P(J);
    forward_kinematics(sk, 1, &t, r.data(), P.data());
    Eigen::VectorXd v(3 * J);
    for (int j = 0; j < J; ++j) v.segment<3>(3 * j) = P[j];
    return v;
  };
  const double h = 1e-6;
  Eigen::MatrixXd fd(L.rows(), L.cols());
  for (int k = 0; k < J; ++k)
    for (int a = 0; a < 3; ++a) {
      auto rp = R, rm = R;
      rp[k] = so3::plus(R[k], Vector3d(Vector3d::Unit(a) * h));
      rm[k] = so3::plus(R[k], Vector3d(Vector3d::Unit(a) * -h));
      fd.col(L.rotation(k) + a) = (positions(s, rp, root) - positions(s, rm, root)) / (2 * h);
    }
  for (int a = 0; a < 3; ++a)
    fd.col(L.translation() + a) = (positions(s, R, root + Vector3d::Unit(a) * h) - positions(s, R, root - Vector3d::Unit(a) * h)) / (2 * h);
  for (int m = 0; m < J; ++m) {
    auto lp = s.bone_lengths(), lm = s.bone_lengths();
    lp[m] += h;
    lm[m] -= h;
    fd.col(L.bone_length(m)) = (positions(s.with_bone_lengths(lp), R, root) - positions(s.with_bone_lengths(lm), R, root)) / (2 * h);
  }
  EXPECT_LT((fd - Jac).cwiseAbs().maxCoeff(), 1e-8);
  // A wrong Jacobian (e.g. left instead of right perturbation) would differ by O(1).
  EXPECT_GT(Jac.cwiseAbs().maxCoeff(), 0.5);
}

TEST(ForwardKinematics, PositionGradientIsTheJacobianTranspose) {
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0, 1);
  Skeleton s = canonical_body();
  const int J = s.size();
  auto lengths = s.bone_lengths();
  for (auto& l : lengths) l *= 1.1;  // not the rest lengths, so a missing length scale shows
  s = s.with_bone_lengths(lengths);
  const std::vector<Quatd> R = random_pose(rng, J, 0.8);
  const Vector3d root(0.2, 0.95, -0.3);
  std::vector<Vector3d> P(J), r(J), rot(J, Vector3d::Zero());
  std::vector<Quatd> G(J);
  forward_kinematics(s, 1, &root, R.data(), P.data(), G.data());
  Eigen::VectorXd rv(3 * J);
  for (int j = 0; j < J; ++j) r[j] = Vector3d(g(rng), g(rng), g(rng)), rv.segment<3>(3 * j) = r[j];
  Vector3d dt = Vector3d::Zero();
  std::vector<double> bone(J, 0.0);
  add_position_gradient(s, P.data(), G.data(), r.data(), rot.data(), dt, bone.data());
  const Eigen::VectorXd expect = position_jacobian(s, root, R.data()).transpose() * rv;
  const FkJacobianLayout L{J};
  double worst = 0;
  for (int k = 0; k < J; ++k) worst = std::max(worst, (rot[k] - expect.segment<3>(L.rotation(k))).norm());
  worst = std::max(worst, (dt - expect.segment<3>(L.translation())).norm());
  for (int m = 0; m < J; ++m) worst = std::max(worst, std::abs(bone[m] - expect[L.bone_length(m)]));
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(expect.cwiseAbs().maxCoeff(), 0.5);
}

// The structured normal matrix is the dense Jacobian's A^T A over the rotation and translation
// columns (the reference), on a posed body with lengths off the rest.
TEST(ForwardKinematics, NormalMatrixIsTheJacobiansGram) {
  std::mt19937 rng(12);
  Skeleton s = canonical_body();
  const int J = s.size();
  auto lengths = s.bone_lengths();
  for (auto& l : lengths) l *= 0.9;
  s = s.with_bone_lengths(lengths);
  const std::vector<Quatd> R = random_pose(rng, J, 0.8);
  const Vector3d root(-0.1, 0.9, 0.4);
  const Eigen::MatrixXd A = position_jacobian(s, root, R.data()).leftCols(3 * J + 3);
  const Eigen::MatrixXd expect = A.transpose() * A, M = position_normal_matrix(s, root, R.data());
  ASSERT_EQ(M.rows(), expect.rows());
  ASSERT_EQ(M.cols(), expect.cols());
  EXPECT_LT((M - expect).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(expect.cwiseAbs().maxCoeff(), 1.0);
  // Per-joint weights: A^T W A, a zero weight leaving the joint out.
  std::vector<double> w(J);
  std::uniform_real_distribution<double> u(0, 2);
  for (auto& x : w) x = u(rng);
  w[5] = 0;
  Eigen::VectorXd W(3 * J);
  for (int j = 0; j < J; ++j) W.segment<3>(3 * j).setConstant(w[j]);
  const Eigen::MatrixXd weighted = A.transpose() * W.asDiagonal() * A;
  EXPECT_LT((position_normal_matrix(s, root, R.data(), w.data()) - weighted).cwiseAbs().maxCoeff(), 1e-12);
}
