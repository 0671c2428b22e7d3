// Temporal smoothing of joint positions (issue 5 baselines; also the denoiser's IK target):
// a Gaussian kernel of width sigma frames, clamped at the clip ends.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace nrmf::tto {

std::vector<Eigen::Vector3d> gaussian_smooth(const std::vector<Eigen::Vector3d>& x, int frames, int joints, double sigma);

}  // namespace nrmf::tto
