// The three fields of DESIGN §1 and their per-joint inputs, shared by training, scoring,
// projection and the TTO priors: pose q_j; velocity
// [q_j, w_j/fps]; acceleration [q_j, w_j/fps, a_j/fps^2], for the 21 modelled joints.
#pragma once

#include <Eigen/Core>
#include <string>

#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf {

enum class FieldKind { Pose = 0, Velocity = 1, Acceleration = 2 };

inline const char* field_name(FieldKind k) {
  static const char* n[] = {"pose", "velocity", "acceleration"};
  return n[int(k)];
}
inline int field_in_dim(FieldKind k) { return 4 + 3 * int(k); }

// Writes one sample's input (21 x in_dim floats). omega/acc may be null for the pose field.
inline void field_features(FieldKind k, const Quatd* theta, const Eigen::Vector3d* omega, const Eigen::Vector3d* acc, double fps,
                           float* out) {
  const int D = field_in_dim(k);
  for (int j = 0; j < kModelledJoints; ++j) {
    float* o = out + j * D;
    const Quatd q = so3::canonical_hemisphere(theta[j]);
    o[0] = float(q.w), o[1] = float(q.x), o[2] = float(q.y), o[3] = float(q.z);
    if (k != FieldKind::Pose)
      for (int a = 0; a < 3; ++a) o[4 + a] = float(omega[j][a] / fps);
    if (k == FieldKind::Acceleration)
      for (int a = 0; a < 3; ++a) o[7 + a] = float(acc[j][a] / (fps * fps));
  }
}

}  // namespace nrmf
