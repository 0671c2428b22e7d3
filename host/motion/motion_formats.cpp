// Motion to BVH and NPY views (DESIGN §4).
#include "host/motion/motion_formats.hpp"

#include "kernels/error.hpp"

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

std::vector<Eigen::Vector3d> joints_from_array(const npy::Array& a, long frames, const std::string& source) {
  npy::require_shape(a, {frames, kCanonicalJoints, 3}, source);
  npy::require_finite(a, source);
  std::vector<Eigen::Vector3d> y(size_t(a.shape[0]) * kCanonicalJoints);
  for (size_t i = 0; i < y.size(); ++i) y[i] = Eigen::Vector3d(a.data[3 * i], a.data[3 * i + 1], a.data[3 * i + 2]);
  return y;
}

std::pair<std::vector<Eigen::Vector3d>, std::vector<double>> partial_joints_from_arrays(const npy::Array& in,
                                                                                        const std::string& joints_source,
                                                                                        const npy::Array& v,
                                                                                        const std::string& visibility_source) {
  npy::require_shape(in, {-1, kCanonicalJoints, 3}, joints_source);
  npy::require_shape(v, {in.shape[0], kCanonicalJoints}, visibility_source);
  npy::require_finite(v, visibility_source);
  std::vector<Eigen::Vector3d> y(size_t(in.shape[0]) * kCanonicalJoints);
  std::vector<double> w(v.data.begin(), v.data.end());
  for (size_t i = 0; i < y.size(); ++i) {
    if (w[i] < 0 || w[i] > 1)
      throw Error(visibility_source + ": visibility must lie in [0, 1], found " + std::to_string(w[i]) + " at " +
                  npy::index_string(v.shape, i));
    y[i] = Eigen::Vector3d(in.data[3 * i], in.data[3 * i + 1], in.data[3 * i + 2]);
    if (w[i] > 0 && !y[i].allFinite())
      throw Error(joints_source + ": non-finite value at " + npy::index_string({in.shape[0], kCanonicalJoints}, i) +
                  " of a seen joint (hidden ones need visibility 0)");
  }
  return {y, w};
}

}  // namespace nrmf
