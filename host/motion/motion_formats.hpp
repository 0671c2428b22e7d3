// A motion as the file formats see it (DESIGN §4): a canonical BVH, and joint positions as a
// (T, J, 3) .npy array.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "host/io/bvh.hpp"
#include "host/io/npy.hpp"
#include "host/motion/motion.hpp"

namespace nrmf {

bvh::File to_bvh(const Motion& m);
// Joint positions (frames x J) as a (T, J, 3) array.
npy::Array positions_array(const std::vector<Eigen::Vector3d>& joints, int frames);
npy::Array positions_array(const Motion& m);
// The inverse: a (T, 22, 3) joints array, its shape (frames: -1 = any) and finiteness checked,
// errors naming `source`.
std::vector<Eigen::Vector3d> joints_from_array(const npy::Array& a, long frames, const std::string& source);
// Partial observations: (T, 22) weights in [0, 1], 0 = hidden; the joints may hold NaN exactly
// where the weight is 0. Returns the joints (hidden ones as given) and the weights.
std::pair<std::vector<Eigen::Vector3d>, std::vector<double>> partial_joints_from_arrays(const npy::Array& joints,
                                                                                        const std::string& joints_source,
                                                                                        const npy::Array& visibility,
                                                                                        const std::string& visibility_source);

}  // namespace nrmf
