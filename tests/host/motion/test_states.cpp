// Motion states (DESIGN §2): analytic constant-rate case and exact re-integration in double.
#include <gtest/gtest.h>

#include "host/import/import.hpp"
#include "host/motion/states.hpp"
#include "host/motion/synthetic.hpp"
#include "test_support.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

double reintegration_error(const Motion& m) {
  const MotionStates s = compute_states(m);
  const auto theta = integrate_states(s.theta.data(), s.omega.data(), s.acc.data(), s.frames - 1, s.joints, s.fps);
  double worst = 0;
  for (size_t i = 0; i < theta.size(); ++i) {
    // Compare as rotations: q and -q are the same pose.
    const Quatd& a = theta[i];
    const Quatd& b = s.theta[i];
    const double d = std::min(std::abs(a.w - b.w) + std::abs(a.x - b.x) + std::abs(a.y - b.y) + std::abs(a.z - b.z),
                              std::abs(a.w + b.w) + std::abs(a.x + b.x) + std::abs(a.y + b.y) + std::abs(a.z + b.z));
    worst = std::max(worst, d);
  }
  return worst;
}

}  // namespace

TEST(States, ConstantRateRotationHasConstantOmegaAndZeroAcceleration) {
  Motion m = synthetic_walk(10);
  const Vector3d rate(0.5, -1.0, 2.0);  // rad/s, body frame
  for (int t = 0; t < m.frames; ++t) m.rotation(t, 5) = so3::plus(so3::exp_quat(Vector3d(0.3, 0.2, 0.1)), Vector3d(rate * (t / m.fps)));
  const MotionStates s = compute_states(m);
  ASSERT_EQ(s.joints, kModelledJoints);
  ASSERT_EQ(int(s.omega.size()), (m.frames - 1) * kModelledJoints);
  ASSERT_EQ(int(s.acc.size()), (m.frames - 2) * kModelledJoints);
  for (int t = 0; t + 1 < m.frames; ++t) EXPECT_LT((s.omega[size_t(t) * s.joints + 4] - rate).norm(), 1e-12);
  for (int t = 0; t + 2 < m.frames; ++t) EXPECT_LT(s.acc[size_t(t) * s.joints + 4].norm(), 1e-9);
}

TEST(States, BodyFrameConvention) {
  // omega_t = Log(R_t^T R_{t+1}) fps: a world-frame (left) rotation shows up conjugated.
  Motion m = synthetic_walk(3);
  const Quatd R0 = so3::exp_quat(Vector3d(0, 0, M_PI / 2));
  const Quatd step = so3::exp_quat(Vector3d(0.01, 0, 0));  // about world X
  m.rotation(0, 1) = R0;
  m.rotation(1, 1) = step * R0;
  const MotionStates s = compute_states(m);
  // R0^T Rx R0 is a rotation about R0^T x = -y.
  EXPECT_LT((s.omega[0] - Vector3d(0, -0.01 * m.fps, 0)).norm(), 1e-9);
}

TEST(States, ReintegrationReproducesSyntheticMotion) { EXPECT_LT(reintegration_error(synthetic_walk(300)), 1e-9); }

TEST(States, ReintegrationReproducesRealMotion) {
  const std::string path = test::data_file("cmu/05_06.bvh");
  NRMF_REQUIRE_DATA(path);
  EXPECT_LT(reintegration_error(import_file(path).motion), 1e-9);
}
