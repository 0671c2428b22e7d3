// Resampling to the internal frame rate at exact times: SLERP of local rotations, LERP of the
// root translation between the bracketing samples (DESIGN §3).
#pragma once

#include <vector>

#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf {

struct Resampled {
  std::vector<double> times;          // output times (s), times[0] == input times[0]
  std::vector<Eigen::Vector3d> root;  // per output frame
  std::vector<Quatd> local;           // per output frame x joints
  std::vector<int> lower;             // index of the input sample at or before each output time
  std::vector<double> weight;         // interpolation weight toward lower + 1
};

// `times` must increase strictly; samples are at those times.
Resampled resample(const std::vector<double>& times, const std::vector<Eigen::Vector3d>& root, const std::vector<Quatd>& local, int joints,
                   double fps);

// Joint positions (frames x joints) sampled at `from_fps` taken to `to_fps` by LERP at the exact
// times k / to_fps covering the span (the last time clamped to the last sample; a `.npy` of
// another rate, --fps). A weight per entry
// (`weights`, may be empty) follows as the smaller of the two bracketing ones, so an entry next
// to a hidden one stays hidden. Returns the frame count.
int resample_joints(std::vector<Eigen::Vector3d>& joints, std::vector<double>& weights, int frames, int joints_per_frame, double from_fps,
                    double to_fps);
// The same without weights, returning the resampled joints (none given: none back); frames_out >= 0
// cuts them to that many frames (what a clip taken to 30 fps and back needs to keep its length).
std::vector<Eigen::Vector3d> resample_joints(std::vector<Eigen::Vector3d> joints, int frames, int joints_per_frame, double from_fps,
                                             double to_fps, int frames_out = -1);

}  // namespace nrmf
