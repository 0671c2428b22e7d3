// The fibre of fibre.hpp: its coordinates from the skeleton's geometry and the moves along it.
#include "kernels/projection/fibre.hpp"

#include "kernels/error.hpp"

namespace nrmf {

using Eigen::Vector3d;

namespace {

// Children shorter than this say too little about the joint's rotation: CMU's collars sit on
// spine3, so spine3 turns freely about them.
constexpr double kMinBone = 0.02;  // m

// Turns joint m + 1 by the body-frame rotation xi, its children turned back.
void turn(const Fibre& fb, int m, const Vector3d& xi, Quatd* q) {
  const int j = m + 1;
  q[j] = so3::canonical_hemisphere(so3::plus(q[j], xi));
  const Quatd back = so3::exp_quat(Vector3d(-xi));
  for (int c : fb.children[size_t(m)]) q[c] = so3::canonical_hemisphere((back * q[c]).normalized());
}

}  // namespace

Vector3d Fibre::direction(size_t i) const {
  const auto [m, d] = slots[i];
  return kind[size_t(m)] == FibreKind::Twist ? axis[size_t(m)] : Vector3d::Unit(d);
}

Fibre fibre_of(const Skeleton& s) {
  if (s.size() != kModelledJoints + 1) throw Error("fibre projection: the skeleton must have the modelled joints plus the root");
  Fibre fb;
  for (int j = 1; j < s.size(); ++j) {
    std::vector<int> ch;
    Vector3d axis = Vector3d::Zero();
    bool colinear = true;
    for (int k = 1; k < s.size(); ++k) {
      if (s.parents[k] != j) continue;
      ch.push_back(k);
      if (s.offsets[k].norm() < kMinBone) continue;
      const Vector3d u = s.offsets[k].normalized();
      if (axis.isZero())
        axis = u;
      else
        colinear = colinear && u.dot(axis) > 0.999;
    }
    const FibreKind kind = !colinear ? FibreKind::Fixed : axis.isZero() ? FibreKind::Free : FibreKind::Twist;
    fb.kind.push_back(kind);
    fb.children.push_back(ch);
    fb.axis.push_back(colinear ? axis : Vector3d::Zero());
    const int dims = kind == FibreKind::Twist ? 1 : kind == FibreKind::Free ? 3 : 0;
    for (int d = 0; d < dims; ++d) fb.slots.emplace_back(j - 1, d);
  }
  return fb;
}

void move_in_fibre(const Fibre& fb, const std::vector<Vector3d>& z, double scale, Quatd* q) {
  for (int m = 0; m < kModelledJoints; ++m) {
    if (fb.kind[size_t(m)] == FibreKind::Free) turn(fb, m, scale * z[size_t(m)], q);
    if (fb.kind[size_t(m)] == FibreKind::Twist) turn(fb, m, scale * z[size_t(m)].x() * fb.axis[size_t(m)], q);
  }
}

void move_in_fibre(const Fibre& fb, const Eigen::VectorXd& dz, Quatd* q) {
  if (dz.size() != long(fb.slots.size())) throw Error("fibre: the step has the wrong number of fibre coordinates");
  std::vector<Vector3d> z(size_t(kModelledJoints), Vector3d::Zero());
  for (size_t i = 0; i < fb.slots.size(); ++i) z[size_t(fb.slots[i].first)][fb.slots[i].second] = dz[long(i)];
  move_in_fibre(fb, z, 1.0, q);
}

}  // namespace nrmf
