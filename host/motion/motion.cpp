// Motion helpers: FK of a whole motion and validation (DESIGN §2).
#include "host/motion/motion.hpp"

#include <cmath>

#include "kernels/error.hpp"

namespace nrmf {

std::vector<Eigen::Vector3d> Motion::joint_positions() const {
  std::vector<Eigen::Vector3d> P(size_t(frames) * joints());
  if (frames > 0) forward_kinematics(skeleton, frames, root.data(), local.data(), P.data());
  return P;
}

void Motion::validate(const std::string& source) const {
  skeleton.validate();
  if (int(root.size()) != frames || local.size() != size_t(frames) * joints())
    throw Error(source + ": motion arrays do not match " + std::to_string(frames) + " frames");
  if (!(fps > 0)) throw Error(source + ": frame rate must be positive");
  for (int t = 0; t < frames; ++t) {
    if (!root[t].allFinite()) throw Error(source + ": root translation of frame " + std::to_string(t) + " is not finite");
    for (int j = 0; j < joints(); ++j) {
      const Quatd& q = rotation(t, j);
      const double n = q.norm();
      if (!std::isfinite(n) || std::abs(n - 1.0) > 1e-6)
        throw Error(source + ": rotation of joint '" + skeleton.names[j] + "' in frame " + std::to_string(t) + " is not a unit quaternion");
    }
  }
}

}  // namespace nrmf
