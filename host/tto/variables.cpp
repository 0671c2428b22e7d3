// The TTO variables' motion, their gradient and Adam's step (variables.hpp).
#include "host/tto/variables.hpp"

#include <cmath>

#include "kernels/parallel/thread_budget.hpp"

namespace nrmf::tto {

Motion to_motion(const Variables& v, double fps) {
  Motion m;
  m.skeleton = v.skeleton();
  m.fps = fps;
  m.frames = v.frames;
  m.root = v.root;
  m.local = v.rot;
  return m;
}

std::vector<Eigen::Vector3d> prior_positions(const Variables& v) {
  const Skeleton s = v.prior_skeleton();
  std::vector<Eigen::Vector3d> p(size_t(v.frames) * s.size());
  forward_kinematics(s, v.frames, v.root.data(), v.rot.data(), p.data());
  return p;
}

Gradient::Gradient(const Variables& v) : root(v.frames), rot(size_t(v.frames) * v.base.size()), bone(v.base.size()) { clear(); }
void Gradient::clear() {
  for (auto& x : root) x.setZero();
  for (auto& x : rot) x.setZero();
  for (auto& x : bone) x = 0;
}

using Eigen::Vector3d;

Adam::Adam(const Variables& v)
    : m_root_(v.frames, Vector3d::Zero()),
      v_root_(v.frames, Vector3d::Zero()),
      m_rot_(v.rot.size(), Vector3d::Zero()),
      v_rot_(v.rot.size(), Vector3d::Zero()),
      m_bone_(v.bone.size(), 0.0),
      v_bone_(v.bone.size(), 0.0) {}

void Adam::step(Variables& v, const Gradient& g, const AdamRates& r, const std::vector<bool>& frozen, bool freeze_bones) {
  parallel::adapt_threads();
  const double b1 = 0.9, b2 = 0.999, eps = 1e-12;
  ++t_;
  const double c1 = 1 - std::pow(b1, t_), c2 = 1 - std::pow(b2, t_);
  auto moments = [&](const Vector3d& gr, Vector3d& m, Vector3d& s) {
    m = b1 * m + (1 - b1) * gr;
    s = b2 * s + (1 - b2) * gr.cwiseProduct(gr);
    return s.sum();
  };
  const int J = v.base.size();
  auto moving = [&](int t) { return frozen.empty() || !frozen[size_t(t)]; };
  // Frames in parallel; the per-frame sums are added in frame order, so the step does not depend
  // on the thread count.
  sums_.assign(size_t(v.frames), {0.0, 0.0});
#pragma omp parallel for schedule(static) if (v.frames >= 32)
  for (int t = 0; t < v.frames; ++t) {
    if (!moving(t)) continue;
    sums_[size_t(t)].first = moments(g.root[t], m_root_[t], v_root_[t]);
    for (int j = 0; j < J; ++j)
      sums_[size_t(t)].second += moments(g.rot[size_t(t) * J + j], m_rot_[size_t(t) * J + j], v_rot_[size_t(t) * J + j]);
  }
  double sum_root = 0, sum_rot = 0;
  long n = 0;
  for (int t = 0; t < v.frames; ++t)
    if (moving(t)) sum_root += sums_[size_t(t)].first, sum_rot += sums_[size_t(t)].second, ++n;
  // r.shared_scale = 0 is plain Adam; otherwise each denominator also gets kappa times the RMS of
  // its kind (root or rotation) over every moving coordinate.
  const double kappa = r.shared_scale;
  const double rms_root = n ? std::sqrt(sum_root / (3.0 * n) / c2) : 0, rms_rot = n ? std::sqrt(sum_rot / (3.0 * n * J) / c2) : 0;
  auto step_of = [&](const Vector3d& m, const Vector3d& s, double rms) {
    return Vector3d((1 + kappa) * (m / c1).array() / ((s / c2).array().sqrt() + kappa * rms + eps));
  };
#pragma omp parallel for schedule(static) if (v.frames >= 32)
  for (int t = 0; t < v.frames; ++t) {
    if (!moving(t)) continue;
    v.root[t] -= r.root * step_of(m_root_[t], v_root_[t], rms_root);
    for (int j = 0; j < J; ++j) {
      const size_t k = size_t(t) * J + j;
      v.rot[k] = so3::canonical_hemisphere(so3::plus(v.rot[k], Vector3d(-r.rotation * step_of(m_rot_[k], v_rot_[k], rms_rot))));
    }
  }
  if (freeze_bones) return;
  for (size_t m = 0; m < v.bone.size(); ++m) {
    m_bone_[m] = b1 * m_bone_[m] + (1 - b1) * g.bone[m];
    v_bone_[m] = b2 * v_bone_[m] + (1 - b2) * g.bone[m] * g.bone[m];
    v.bone[m] = std::max(0.0, v.bone[m] - r.bone * (m_bone_[m] / c1) / (std::sqrt(v_bone_[m] / c2) + eps));
  }
}

}  // namespace nrmf::tto
