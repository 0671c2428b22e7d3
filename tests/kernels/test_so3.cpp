// SO(3) module tests: round trips at identity, tiny, random and near-pi points; Jacobians against
// finite differences; Euler orders; hemisphere handling (DESIGN §2).
#include <gtest/gtest.h>

#include <random>

#include "kernels/so3/so3.hpp"

using namespace nrmf::so3;

namespace {

template <typename T>
std::vector<Vec3<T>> test_vectors(std::mt19937& rng) {
  std::vector<Vec3<T>> v = {Vec3<T>::Zero(),
                            Vec3<T>(T(1e-9), 0, 0),
                            Vec3<T>(T(1e-5), T(-2e-5), T(3e-6)),
                            Vec3<T>(T(0.3), T(-0.2), T(0.1)),
                            Vec3<T>(T(M_PI) - T(1e-4), 0, 0),
                            Vec3<T>(0, T(M_PI) - T(1e-6), 0)};
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, M_PI);
  for (int i = 0; i < 200; ++i) {
    Vec3<double> a(n(rng), n(rng), n(rng));
    v.push_back((a.normalized() * u(rng)).template cast<T>());
  }
  return v;
}

template <typename T>
T tol() {
  return sizeof(T) == 4 ? T(2e-5) : T(1e-12);
}

template <typename T>
void check_round_trips() {
  std::mt19937 rng(1);
  for (const auto& xi : test_vectors<T>(rng)) {
    const Vec3<T> back = log_quat(exp_quat(xi));
    // Near pi a float quaternion's angle is only good to ~sqrt(eps).
    const T eps = xi.norm() > T(3) ? (sizeof(T) == 4 ? T(2e-3) : T(1e-7)) : tol<T>() * (T(1) + xi.norm());
    EXPECT_LT((back - xi).norm(), eps) << xi.transpose();
    const Mat3<T> R = exp(xi);
    EXPECT_LT((R * R.transpose() - Mat3<T>::Identity()).norm(), T(10) * tol<T>());
    EXPECT_NEAR(R.determinant(), T(1), T(10) * tol<T>());
    EXPECT_LT((log(R) - xi).norm(), eps) << xi.transpose();
    const Quat<T> q = quat_from_matrix(R);
    EXPECT_GE(q.w, T(0));
    EXPECT_LT((matrix_from_quat(q) - R).norm(), T(10) * tol<T>());
    const AxisAngle<T> aa = axis_angle_from_quat(q);
    EXPECT_LT((matrix_from_quat(quat_from_axis_angle(aa)) - R).norm(), T(100) * tol<T>());
  }
}

}  // namespace

TEST(So3, RoundTripsDouble) { check_round_trips<double>(); }
TEST(So3, RoundTripsFloat) { check_round_trips<float>(); }

TEST(So3, HatVeeAndAct) {
  const Vec3<double> a(0.3, -1.2, 2.0), b(-0.7, 0.4, 0.9);
  EXPECT_LT((hat(a) * b - a.cross(b)).norm(), 1e-15);
  EXPECT_LT((vee(hat(a)) - a).norm(), 1e-15);
  const Quat<double> q = exp_quat(Vec3<double>(0.4, 0.1, -0.8));
  EXPECT_LT((act(q, b) - matrix_from_quat(q) * b).norm(), 1e-14);
  EXPECT_LT((matrix_from_quat(compose(q, inverse(q))) - Mat3<double>::Identity()).norm(), 1e-14);
}

TEST(So3, ExpIsRotationAboutAxis) {
  // Exp(t e_z) rotates e_x to (cos t, sin t, 0): pins the sign convention.
  const double t = 0.7;
  const Vec3<double> v = exp(Vec3<double>(0, 0, t)) * Vec3<double>::UnitX();
  EXPECT_NEAR(v.x(), std::cos(t), 1e-15);
  EXPECT_NEAR(v.y(), std::sin(t), 1e-15);
}

// q = s * t with s a swing normal to u and t a turn by tau about u: twist_angle returns tau, for
// either sign of q and across the +-pi seam.
TEST(So3, TwistAngleSplitsOffTheSwing) {
  const Vec3<double> u = Vec3<double>(0.3, -0.5, 0.8).normalized();
  const Vec3<double> normal = u.cross(Vec3<double>::UnitX()).normalized();
  for (double tau : {-3.0, -1.2, 0.0, 0.4, 2.9}) {
    const Quat<double> q = exp_quat(Vec3<double>(1.1 * normal)) * exp_quat(Vec3<double>(tau * u));
    EXPECT_NEAR(twist_angle(q, u), tau, 1e-12) << tau;
    EXPECT_NEAR(std::cos(twist_angle(q.negated(), u) - tau), 1.0, 1e-12) << tau;
  }
  // A rotation about an axis normal to u has no twist about u.
  EXPECT_NEAR(twist_angle(exp_quat(Vec3<double>(0.9 * normal)), u), 0.0, 1e-12);
}

TEST(So3, HemisphereAndDistance) {
  const Quat<double> q = exp_quat(Vec3<double>(0.2, 0.5, -0.1));
  const Quat<double> n = q.negated();
  EXPECT_GE(canonical_hemisphere(n).w, 0.0);
  // q and -q are the same rotation: log, distance and matrix agree.
  EXPECT_LT((log_quat(n) - log_quat(q)).norm(), 1e-14);
  EXPECT_NEAR(geodesic_distance(q, n), 0.0, 1e-7);
  // The half-angle distance of a rotation by phi from the identity is phi/2.
  const double phi = 1.3;
  EXPECT_NEAR(geodesic_distance(Quat<double>::identity(), exp_quat(Vec3<double>(0, phi, 0))), phi / 2, 1e-12);
  // Log picks the short way round: a rotation by pi + 0.1 is one by pi - 0.1 about -axis.
  const Vec3<double> l = log_quat(exp_quat(Vec3<double>(M_PI + 0.1, 0, 0)));
  EXPECT_NEAR(l.x(), -(M_PI - 0.1), 1e-12);
}

TEST(So3, PlusMinusAreInverse) {
  std::mt19937 rng(2);
  for (const auto& xi : test_vectors<double>(rng)) {
    if (xi.norm() > 3.0) continue;
    const Quat<double> q = exp_quat(Vec3<double>(1.0, -0.5, 0.3));
    EXPECT_LT((minus(plus(q, xi), q) - xi).norm(), 1e-11);
    const Mat3<double> R = exp(Vec3<double>(1.0, -0.5, 0.3));
    EXPECT_LT((minus(plus(R, xi), R) - xi).norm(), 1e-11);
  }
}

TEST(So3, RightJacobianMatchesFiniteDifference) {
  std::mt19937 rng(3);
  const double h = 1e-6;
  for (const auto& xi : test_vectors<double>(rng)) {
    if (xi.norm() > 3.0) continue;
    const Mat3<double> Jr = right_jacobian(xi);
    const Mat3<double> Jri = right_jacobian_inverse(xi);
    Mat3<double> fd, fdi;
    for (int k = 0; k < 3; ++k) {
      const Vec3<double> d = Vec3<double>::Unit(k) * h;
      // Exp(xi + d) = Exp(xi) Exp(Jr d)  ->  Jr e_k = minus(Exp(xi + d), Exp(xi)) / h
      fd.col(k) = (minus(exp_quat<double>(xi + d), exp_quat(xi)) - minus(exp_quat<double>(xi - d), exp_quat(xi))) / (2 * h);
      // Log(Exp(xi) Exp(d)) = xi + Jr^{-1} d
      fdi.col(k) = (log_quat(plus(exp_quat(xi), d)) - log_quat(plus<double>(exp_quat(xi), -d))) / (2 * h);
    }
    EXPECT_LT((fd - Jr).norm(), 1e-8) << xi.transpose();
    EXPECT_LT((fdi - Jri).norm(), 1e-7) << xi.transpose();
    EXPECT_LT((Jr * Jri - Mat3<double>::Identity()).norm(), 1e-10);
  }
}

TEST(So3, EulerAllOrdersRoundTrip) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-M_PI, M_PI), h(-M_PI / 2 + 0.01, M_PI / 2 - 0.01);
  for (const char* name : {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}) {
    EulerOrder order;
    ASSERT_TRUE(EulerOrder::parse(name, order));
    EXPECT_EQ(order.name(), name);
    for (int i = 0; i < 100; ++i) {
      const Vec3<double> a(u(rng), h(rng), u(rng));
      const Mat3<double> R = matrix_from_euler(order, a);
      // Composition order pins the BVH convention: channels apply left to right.
      const Mat3<double> expect =
          axis_rotation(order.axes[0], a[0]) * axis_rotation(order.axes[1], a[1]) * axis_rotation(order.axes[2], a[2]);
      EXPECT_LT((R - expect).norm(), 1e-14);
      const Vec3<double> back = euler_from_matrix(order, R);
      EXPECT_LT((back - a).norm(), 1e-9) << name;
    }
    // Gimbal lock: any decomposition must rebuild the same matrix.
    for (double mid : {M_PI / 2, -M_PI / 2}) {
      const Mat3<double> R = matrix_from_euler(order, Vec3<double>(0.4, mid, -0.3));
      EXPECT_LT((matrix_from_euler(order, euler_from_matrix(order, R)) - R).norm(), 1e-7) << name;
    }
  }
  EulerOrder bad;
  EXPECT_FALSE(EulerOrder::parse("XXY", bad));
  EXPECT_FALSE(EulerOrder::parse("XY", bad));
}

TEST(So3, AnglesBeyond180AreTheSameRotation) {
  EulerOrder zyx;
  ASSERT_TRUE(EulerOrder::parse("ZYX", zyx));
  const Vec3<double> a(0.5, 0.2, -0.4);
  const Vec3<double> wrapped(0.5 + 2 * M_PI, 0.2, -0.4 - 4 * M_PI);
  EXPECT_LT((matrix_from_euler(zyx, a) - matrix_from_euler(zyx, wrapped)).norm(), 1e-12);
}

TEST(So3, SlerpEndpointsAndMidpoint) {
  const Quat<double> a = exp_quat(Vec3<double>(0.1, 0.2, 0.3));
  const Quat<double> b = exp_quat(Vec3<double>(-0.5, 0.9, 0.0));
  EXPECT_NEAR(geodesic_distance(slerp(a, b, 0.0), a), 0.0, 1e-7);
  EXPECT_NEAR(geodesic_distance(slerp(a, b, 1.0), b), 0.0, 1e-7);
  const Quat<double> m = slerp(a, b.negated(), 0.5);
  EXPECT_NEAR(geodesic_distance(m, a), geodesic_distance(m, b), 1e-12);
  EXPECT_NEAR(geodesic_distance(m, a), geodesic_distance(a, b) / 2, 1e-12);
}
