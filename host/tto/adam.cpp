// Adam with bias correction over root, rotations (right-plus) and bones.
#include "host/tto/adam.hpp"

#include <cmath>

namespace nrmf::tto {

using Eigen::Vector3d;

Adam::Adam(const Variables& v)
    : m_root_(v.frames, Vector3d::Zero()), v_root_(v.frames, Vector3d::Zero()), m_rot_(v.rot.size(), Vector3d::Zero()),
      v_rot_(v.rot.size(), Vector3d::Zero()), m_bone_(v.bone.size(), 0.0), v_bone_(v.bone.size(), 0.0) {}

void Adam::step(Variables& v, const Gradient& g, const AdamRates& r, const std::vector<bool>& frozen, bool freeze_bones) {
  const double b1 = 0.9, b2 = 0.999, eps = 1e-12;
  ++t_;
  const double c1 = 1 - std::pow(b1, t_), c2 = 1 - std::pow(b2, t_);
  auto upd = [&](const Vector3d& gr, Vector3d& m, Vector3d& s) {
    m = b1 * m + (1 - b1) * gr;
    s = b2 * s + (1 - b2) * gr.cwiseProduct(gr);
    return Vector3d((m / c1).array() / ((s / c2).array().sqrt() + eps));
  };
  const int J = v.base.size();
  for (int t = 0; t < v.frames; ++t) {
    if (!frozen.empty() && frozen[size_t(t)]) continue;
    v.root[t] -= r.root * upd(g.root[t], m_root_[t], v_root_[t]);
    for (int j = 0; j < J; ++j) {
      const size_t k = size_t(t) * J + j;
      v.rot[k] = so3::canonical_hemisphere(so3::plus(v.rot[k], Vector3d(-r.rotation * upd(g.rot[k], m_rot_[k], v_rot_[k]))));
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
