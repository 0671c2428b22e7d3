// A motion on a skeleton: root translation and local rotations per frame (DESIGN §2 conventions:
// metres, Y up, 30 fps internal, quaternions (w,x,y,z) with w >= 0 when stored).
#pragma once

#include <string>
#include <vector>

#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf {

constexpr double kInternalFps = 30.0;

struct Motion {
  Skeleton skeleton;
  double fps = kInternalFps;
  int frames = 0;
  std::vector<Eigen::Vector3d> root;  // frames
  std::vector<Quatd> local;           // frames x J; joint 0 is the root orientation

  int joints() const { return skeleton.size(); }
  Quatd& rotation(int t, int j) { return local[size_t(t) * joints() + j]; }
  const Quatd& rotation(int t, int j) const { return local[size_t(t) * joints() + j]; }
  std::vector<Eigen::Vector3d> joint_positions() const;  // frames x J
  // Throws when arrays disagree in size or hold non-finite or non-unit rotations.
  void validate(const std::string& source) const;
};

}  // namespace nrmf
