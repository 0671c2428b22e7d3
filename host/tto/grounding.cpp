// Upright torso and foot-planted root trajectory for generated motions (host/tto/grounding.hpp).
#include "host/tto/grounding.hpp"

#include <algorithm>
#include <cmath>

#include "host/tto/smoothing.hpp"

namespace nrmf::tto {

namespace {

using Eigen::Vector3d;

// Canonical SMPL-22 indices: the spine chain and, per side, ankle and foot.
constexpr int kSpine[3] = {3, 6, 9};
constexpr int kNeck = 12;
constexpr int kFeet[2][2] = {{7, 10}, {8, 11}};

}  // namespace

Vector3d torso_direction(const Skeleton& s, const Quatd& root_rotation, const Quatd* theta) {
  Quatd g = root_rotation;
  Vector3d p = so3::act(g, s.offsets[kSpine[0]]);
  for (int k = 0; k < 3; ++k) {
    g = g * theta[kSpine[k] - 1];
    p += so3::act(g, s.offsets[k < 2 ? kSpine[k + 1] : kNeck]);
  }
  return p;
}

double keep_upright(const Skeleton& s, const Quatd& root_rotation, Quatd* theta, double max_tilt) {
  const Vector3d torso = torso_direction(s, root_rotation, theta);
  const double n = torso.norm();
  if (!(n > 1e-9)) return 0;
  const double tilt = std::acos(std::clamp(torso.y() / n, -1.0, 1.0));
  if (tilt <= max_tilt) return tilt;
  const Vector3d axis = torso.cross(Vector3d::UnitY());
  if (axis.norm() < 1e-12) return tilt;
  // One world rotation per spine joint, applied in its parent's frame: R <- P^-1 C P R.
  const Quatd c = so3::exp_quat(Vector3d(axis.normalized() * ((tilt - max_tilt) / 3)));
  Quatd parent = root_rotation;
  for (int k = 0; k < 3; ++k) {
    Quatd& r = theta[kSpine[k] - 1];
    r = so3::canonical_hemisphere((so3::inverse(parent) * c * parent * r).normalized());
    parent = parent * r;
  }
  return tilt;
}

double keep_standing(const Skeleton& s, const Quatd& root_rotation, Quatd* theta, double min_ratio, double rate) {
  constexpr int kHip[2] = {1, 2}, kKnee[2] = {4, 5}, kAnkle[2] = {7, 8};
  double ratio[2];
  for (int side = 0; side < 2; ++side) {
    const Quatd g_hip = root_rotation * theta[kHip[side] - 1];
    const Quatd g_knee = g_hip * theta[kKnee[side] - 1];
    const Vector3d ankle = so3::act(root_rotation, s.offsets[kHip[side]]) + so3::act(g_hip, s.offsets[kKnee[side]]) +
                           so3::act(g_knee, s.offsets[kAnkle[side]]);
    const double rest = -s.offsets[kHip[side]].y() + s.offsets[kKnee[side]].norm() + s.offsets[kAnkle[side]].norm();
    ratio[side] = rest > 0 ? -ankle.y() / rest : 1.0;
  }
  const int side = ratio[0] >= ratio[1] ? 0 : 1;
  if (ratio[side] >= min_ratio) return ratio[side];
  for (int j : {kHip[side], kKnee[side]}) {
    Quatd& r = theta[j - 1];
    r = so3::canonical_hemisphere(so3::exp_quat(Vector3d((1 - rate) * so3::log_quat(r))));
  }
  return ratio[side];
}

void ground_on_floor(Motion& m, const GroundOptions& o) {
  const int T = m.frames, J = m.joints();
  if (T == 0 || J <= kFeet[1][1]) return;
  Motion at_origin = m;
  at_origin.root.assign(size_t(T), Vector3d::Zero());
  const std::vector<Vector3d> P = at_origin.joint_positions();
  auto joint = [&](int t, int j) -> const Vector3d& { return P[size_t(t) * J + j]; };
  auto side_low = [&](int t, int side) { return std::min(joint(t, kFeet[side][0]).y(), joint(t, kFeet[side][1]).y()); };
  std::vector<Vector3d> height(size_t(T), Vector3d::Zero());
  std::vector<Vector3d> root(static_cast<size_t>(T));
  const Vector3d start = m.root.empty() ? Vector3d::Zero() : m.root[0];
  int stance = side_low(0, 0) <= side_low(0, 1) ? 0 : 1;
  root[0] = Vector3d(start.x(), 0, start.z());
  for (int t = 0; t < T; ++t) {
    if (side_low(t, 1 - stance) < side_low(t, stance) - o.switch_margin) stance = 1 - stance;
    if (t > 0) {
      // The stance foot's toe stays where it was: the root moves by the opposite of its step.
      const Vector3d step = joint(t, kFeet[stance][1]) - joint(t - 1, kFeet[stance][1]);
      root[size_t(t)] = root[size_t(t) - 1] - Vector3d(step.x(), 0, step.z());
    }
    height[size_t(t)].x() = o.foot_height - std::min(side_low(t, 0), side_low(t, 1));
  }
  const std::vector<Vector3d> smooth = o.smooth_sigma > 0 ? gaussian_smooth(height, T, 1, o.smooth_sigma) : height;
  m.root.resize(size_t(T));
  for (int t = 0; t < T; ++t) m.root[size_t(t)] = Vector3d(root[size_t(t)].x(), smooth[size_t(t)].x(), root[size_t(t)].z());
}

}  // namespace nrmf::tto
