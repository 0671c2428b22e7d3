// Motion to BVH and NPY views (DESIGN §4).
#include "host/motion/motion_formats.hpp"

namespace nrmf {

bvh::File to_bvh(const Motion& m) { return bvh::from_motion(m.skeleton, m.fps, m.frames, m.root.data(), m.local.data()); }

npy::Array positions_array(const std::vector<Eigen::Vector3d>& joints, int frames) {
  npy::Array a;
  a.shape = {frames, frames ? long(joints.size()) / frames : 0, 3};
  a.data.reserve(joints.size() * 3);
  for (const auto& p : joints)
    for (int k = 0; k < 3; ++k) a.data.push_back(p[k]);
  return a;
}

npy::Array positions_array(const Motion& m) { return positions_array(m.joint_positions(), m.frames); }

}  // namespace nrmf
