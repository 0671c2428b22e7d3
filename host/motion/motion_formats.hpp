// A motion as the file formats see it (DESIGN §4): a canonical BVH, and joint positions as a
// (T, J, 3) .npy array.
#pragma once

#include <vector>

#include "host/io/bvh.hpp"
#include "host/io/npy.hpp"
#include "host/motion/motion.hpp"

namespace nrmf {

bvh::File to_bvh(const Motion& m);
// Joint positions (frames x J) as a (T, J, 3) array.
npy::Array positions_array(const std::vector<Eigen::Vector3d>& joints, int frames);
npy::Array positions_array(const Motion& m);

}  // namespace nrmf
