// SO(3) vocabulary for nrmf (DESIGN §2): exp/log, hat/vee, quaternion <-> matrix <-> axis-angle,
// BVH Euler orders, right plus/minus, right Jacobians and the half-angle geodesic distance.
// Quaternions are (w, x, y, z); perturbations act on the right: plus(R, xi) = R * Exp(xi).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <limits>
#include <cmath>
#include <string>

namespace nrmf::so3 {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

// A unit quaternion with explicit component names, so (w, x, y, z) order is never ambiguous.
template <typename T>
struct Quat {
  T w = T(1), x = T(0), y = T(0), z = T(0);

  static Quat identity() { return {}; }
  Vec3<T> vec() const { return {x, y, z}; }
  T dot(const Quat& o) const { return w * o.w + x * o.x + y * o.y + z * o.z; }
  T norm() const { return std::sqrt(dot(*this)); }
  Quat normalized() const {
    const T n = norm();
    return {w / n, x / n, y / n, z / n};
  }
  Quat conjugate() const { return {w, -x, -y, -z}; }
  Quat negated() const { return {-w, -x, -y, -z}; }
  template <typename U>
  Quat<U> cast() const {
    return {U(w), U(x), U(y), U(z)};
  }
};

// Stored quaternions live in the w >= 0 hemisphere (DESIGN §2).
template <typename T>
Quat<T> canonical_hemisphere(const Quat<T>& q) {
  return q.w < T(0) ? q.negated() : q;
}

template <typename T>
Quat<T> operator*(const Quat<T>& a, const Quat<T>& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

template <typename T>
Quat<T> compose(const Quat<T>& a, const Quat<T>& b) {
  return a * b;
}
template <typename T>
Quat<T> inverse(const Quat<T>& q) {
  return q.conjugate();
}
template <typename T>
Mat3<T> inverse(const Mat3<T>& R) {
  return R.transpose();
}

// Rotates v by q (q v q*), written out to avoid forming the matrix.
template <typename T>
Vec3<T> act(const Quat<T>& q, const Vec3<T>& v) {
  const Vec3<T> u = q.vec();
  const Vec3<T> t = T(2) * u.cross(v);
  return v + q.w * t + u.cross(t);
}
template <typename T>
Vec3<T> act(const Mat3<T>& R, const Vec3<T>& v) {
  return R * v;
}

template <typename T>
Mat3<T> hat(const Vec3<T>& v) {
  Mat3<T> m;
  m << T(0), -v.z(), v.y(), v.z(), T(0), -v.x(), -v.y(), v.x(), T(0);
  return m;
}
template <typename T>
Vec3<T> vee(const Mat3<T>& m) {
  return {T(0.5) * (m(2, 1) - m(1, 2)), T(0.5) * (m(0, 2) - m(2, 0)), T(0.5) * (m(1, 0) - m(0, 1))};
}

// Below this angle the closed forms lose digits and the Taylor series take over.
template <typename T>
constexpr T small_angle() {
  return sizeof(T) == 4 ? T(1e-3) : T(1e-6);
}

template <typename T>
Quat<T> exp_quat(const Vec3<T>& xi) {
  const T theta2 = xi.squaredNorm();
  const T theta = std::sqrt(theta2);
  T w, s;  // s = sin(theta/2)/theta
  if (theta < small_angle<T>()) {
    w = T(1) - theta2 / T(8);
    s = T(0.5) - theta2 / T(48);
  } else {
    w = std::cos(theta / T(2));
    s = std::sin(theta / T(2)) / theta;
  }
  return {w, s * xi.x(), s * xi.y(), s * xi.z()};
}

// Log of a unit quaternion; the result has norm <= pi (the shorter of q and -q is taken).
template <typename T>
Vec3<T> log_quat(const Quat<T>& q_in) {
  const Quat<T> q = canonical_hemisphere(q_in);
  const Vec3<T> v = q.vec();
  const T n = v.norm();
  if (n < small_angle<T>()) {
    // 2 atan(n/w)/n = (2/w) (1 - n^2/(3 w^2)) + O(n^4)
    const T w = q.w;
    return (T(2) / w) * (T(1) - n * n / (T(3) * w * w)) * v;
  }
  return (T(2) * std::atan2(n, q.w) / n) * v;
}

template <typename T>
Mat3<T> matrix_from_quat(const Quat<T>& q) {
  const T w = q.w, x = q.x, y = q.y, z = q.z;
  Mat3<T> R;
  R << T(1) - T(2) * (y * y + z * z), T(2) * (x * y - w * z), T(2) * (x * z + w * y),  //
      T(2) * (x * y + w * z), T(1) - T(2) * (x * x + z * z), T(2) * (y * z - w * x),   //
      T(2) * (x * z - w * y), T(2) * (y * z + w * x), T(1) - T(2) * (x * x + y * y);
  return R;
}

// Shepperd's method: pivot on the largest of w, x, y, z so the square root never nears zero.
template <typename T>
Quat<T> quat_from_matrix(const Mat3<T>& R) {
  const T tr = R.trace();
  Quat<T> q;
  if (tr >= R(0, 0) && tr >= R(1, 1) && tr >= R(2, 2)) {
    const T s = std::sqrt(T(1) + tr) * T(2);
    q = {T(0.25) * s, (R(2, 1) - R(1, 2)) / s, (R(0, 2) - R(2, 0)) / s, (R(1, 0) - R(0, 1)) / s};
  } else if (R(0, 0) >= R(1, 1) && R(0, 0) >= R(2, 2)) {
    const T s = std::sqrt(T(1) + R(0, 0) - R(1, 1) - R(2, 2)) * T(2);
    q = {(R(2, 1) - R(1, 2)) / s, T(0.25) * s, (R(0, 1) + R(1, 0)) / s, (R(0, 2) + R(2, 0)) / s};
  } else if (R(1, 1) >= R(2, 2)) {
    const T s = std::sqrt(T(1) + R(1, 1) - R(0, 0) - R(2, 2)) * T(2);
    q = {(R(0, 2) - R(2, 0)) / s, (R(0, 1) + R(1, 0)) / s, T(0.25) * s, (R(1, 2) + R(2, 1)) / s};
  } else {
    const T s = std::sqrt(T(1) + R(2, 2) - R(0, 0) - R(1, 1)) * T(2);
    q = {(R(1, 0) - R(0, 1)) / s, (R(0, 2) + R(2, 0)) / s, (R(1, 2) + R(2, 1)) / s, T(0.25) * s};
  }
  return canonical_hemisphere(q.normalized());
}

template <typename T>
Mat3<T> exp(const Vec3<T>& xi) {
  return matrix_from_quat(exp_quat(xi));
}
template <typename T>
Vec3<T> log(const Mat3<T>& R) {
  return log_quat(quat_from_matrix(R));
}

// Axis-angle as (unit axis, angle); the zero rotation reports axis +X.
template <typename T>
struct AxisAngle {
  Vec3<T> axis = Vec3<T>::UnitX();
  T angle = T(0);
};
template <typename T>
Quat<T> quat_from_axis_angle(const AxisAngle<T>& aa) {
  return exp_quat<T>(aa.axis.normalized() * aa.angle);
}
template <typename T>
AxisAngle<T> axis_angle_from_quat(const Quat<T>& q) {
  const Vec3<T> xi = log_quat(q);
  const T angle = xi.norm();
  if (angle == T(0)) return {};
  return {xi / angle, angle};
}

// Right plus/minus (DESIGN §2): plus(R, xi) = R Exp(xi), minus(R2, R1) = Log(R1^T R2).
template <typename T>
Quat<T> plus(const Quat<T>& q, const Vec3<T>& xi) {
  return q * exp_quat(xi);
}
template <typename T>
Vec3<T> minus(const Quat<T>& q2, const Quat<T>& q1) {
  return log_quat(q1.conjugate() * q2);
}
template <typename T>
Mat3<T> plus(const Mat3<T>& R, const Vec3<T>& xi) {
  return R * exp(xi);
}
template <typename T>
Vec3<T> minus(const Mat3<T>& R2, const Mat3<T>& R1) {
  return log<T>(R1.transpose() * R2);
}

// Right Jacobian: Exp(xi + d) ~= Exp(xi) Exp(Jr(xi) d).
template <typename T>
Mat3<T> right_jacobian(const Vec3<T>& xi) {
  const T theta2 = xi.squaredNorm();
  const T theta = std::sqrt(theta2);
  const Mat3<T> W = hat(xi);
  T a, b;  // a = (1 - cos t)/t^2, b = (t - sin t)/t^3
  if (theta < T(10) * small_angle<T>()) {
    a = T(0.5) - theta2 / T(24);
    b = T(1) / T(6) - theta2 / T(120);
  } else {
    a = (T(1) - std::cos(theta)) / theta2;
    b = (theta - std::sin(theta)) / (theta2 * theta);
  }
  return Mat3<T>::Identity() - a * W + b * W * W;
}

// Inverse right Jacobian: Log(Exp(xi) Exp(d)) ~= xi + Jr^{-1}(xi) d; singular only at |xi| = 2 pi.
template <typename T>
Mat3<T> right_jacobian_inverse(const Vec3<T>& xi) {
  const T theta2 = xi.squaredNorm();
  const T theta = std::sqrt(theta2);
  const Mat3<T> W = hat(xi);
  T c;  // c = 1/t^2 - cot(t/2)/(2t)
  if (theta < T(10) * small_angle<T>()) {
    c = T(1) / T(12) + theta2 / T(720);
  } else {
    c = T(1) / theta2 - (T(1) / std::tan(theta / T(2))) / (T(2) * theta);
  }
  return Mat3<T>::Identity() + T(0.5) * W + c * W * W;
}
template <typename T>
Mat3<T> left_jacobian(const Vec3<T>& xi) {
  return right_jacobian<T>(-xi);
}

// Half-angle geodesic distance of DESIGN §2 for one joint: arccos |<q, q'>|, in [0, pi/2].
// Evaluated as atan2(|vec(q^-1 q')|, |<q, q'>|), the same value without arccos's loss of
// digits near zero distance.
template <typename T>
T geodesic_distance(const Quat<T>& a, const Quat<T>& b) {
  const Quat<T> r = a.conjugate() * b;
  return std::atan2(r.vec().norm(), std::abs(r.w));
}
// Mean over joints of the half-angle distance (the pose distance d_R of DESIGN §2).
template <typename T>
T pose_distance(const Quat<T>* a, const Quat<T>* b, int joints) {
  T s = T(0);
  for (int j = 0; j < joints; ++j) s += geodesic_distance(a[j], b[j]);
  return s / T(joints);
}

// Swing-twist split q = s * t, t a turn about the unit axis u (q's body frame) and s a swing about
// an axis normal to u: the angle of t, in (-pi, pi]. vec(q) . u = cos(s/2) sin(t/2) and
// w = cos(s/2) cos(t/2), so the swing cancels (a negated q gives the same angle modulo 2 pi).
template <typename T>
T twist_angle(const Quat<T>& q, const Vec3<T>& u) {
  const T a = T(2) * std::atan2(q.vec().dot(u), q.w);
  return a > T(M_PI) ? a - T(2 * M_PI) : a <= T(-M_PI) ? a + T(2 * M_PI) : a;
}

// Spherical linear interpolation along the shorter arc.
template <typename T>
Quat<T> slerp(const Quat<T>& a, const Quat<T>& b_in, T t) {
  const Quat<T> b = a.dot(b_in) < T(0) ? b_in.negated() : b_in;
  const Vec3<T> xi = log_quat(a.conjugate() * b);
  return canonical_hemisphere((a * exp_quat<T>(t * xi)).normalized());
}

// ---- Euler angles in the six BVH channel orders ------------------------------------------------
// Order "ZYX" means channels Zrotation Yrotation Xrotation: R = Rz(a0) * Ry(a1) * Rx(a2).
enum class Axis : int { X = 0, Y = 1, Z = 2 };
struct EulerOrder {
  std::array<Axis, 3> axes{Axis::Z, Axis::Y, Axis::X};
  static bool parse(const std::string& s, EulerOrder& out);  // "XYZ", "ZYX", ... (case-insensitive)
  std::string name() const {
    std::string s;
    for (Axis a : axes) s += char('X' + int(a));
    return s;
  }
  bool valid() const { return axes[0] != axes[1] && axes[1] != axes[2] && axes[0] != axes[2]; }
};
inline bool EulerOrder::parse(const std::string& s, EulerOrder& out) {
  if (s.size() != 3) return false;
  for (int i = 0; i < 3; ++i) {
    const char c = char(s[i] & ~0x20);
    if (c < 'X' || c > 'Z') return false;
    out.axes[i] = Axis(c - 'X');
  }
  return out.valid();
}

template <typename T>
Mat3<T> axis_rotation(Axis a, T angle) {
  const T c = std::cos(angle), s = std::sin(angle);
  Mat3<T> R = Mat3<T>::Identity();
  const int i = (int(a) + 1) % 3, j = (int(a) + 2) % 3;
  R(i, i) = c;
  R(i, j) = -s;
  R(j, i) = s;
  R(j, j) = c;
  return R;
}

template <typename T>
Mat3<T> matrix_from_euler(const EulerOrder& order, const Vec3<T>& angles) {
  return axis_rotation(order.axes[0], angles[0]) * axis_rotation(order.axes[1], angles[1]) * axis_rotation(order.axes[2], angles[2]);
}

// Angles (a0, a1, a2) with R = R_{ax0}(a0) R_{ax1}(a1) R_{ax2}(a2), a1 in [-pi/2, pi/2].
// At gimbal lock (|a1| = pi/2) a2 is set to 0 and a0 absorbs the rest.
template <typename T>
Vec3<T> euler_from_matrix(const EulerOrder& order, const Mat3<T>& R) {
  const int i = int(order.axes[0]), j = int(order.axes[1]), k = int(order.axes[2]);
  // sign = +1 when (i, j, k) is a cyclic permutation of (x, y, z).
  const T sign = ((j - i + 3) % 3 == 1) ? T(1) : T(-1);
  // For R = Ri(a) Rj(b) Rk(c): R(i,k) = sign*sin(b), R(j,k) = -sign*sin(a)cos(b), R(k,k) = cos(a)cos(b),
  // R(i,j) = -sign*cos(b)sin(c), R(i,i) = cos(b)cos(c).
  const T sb = std::clamp(sign * R(i, k), T(-1), T(1));
  const T b = std::asin(sb);
  T a, c;
  if (std::abs(sb) < T(1) - T(64) * std::numeric_limits<T>::epsilon()) {
    a = std::atan2(-sign * R(j, k), R(k, k));
    c = std::atan2(-sign * R(i, j), R(i, i));
  } else {
    c = T(0);
    // With c = 0 the (j, i) and (j, j) entries give a0 directly.
    a = std::atan2(sign * R(k, j), R(j, j));
  }
  return {a, b, c};
}

}  // namespace nrmf::so3
