// What the task commands share (DESIGN §4): the model option, the backend of the common options,
// reading joints and partial observations with their checks, writing a fit atomically.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "host/cli/cli.hpp"
#include "host/model/backend.hpp"
#include "host/model/model.hpp"
#include "host/tto/task_result.hpp"

namespace nrmf::cli {

// --backend and --vk-device of the common options.
Backend open_backend(const CommonOptions& o);
// Joints .npy, and when their paths are set a canonical BVH and an AMASS-style .npz (SMPL
// pipelines), all formatted before any is written.
void write_fit(const tto::TaskResult& r, const std::string& npy_path, const std::string& bvh_path, const std::string& npz_path = "");
// Reads a (T,22,3) joints array, checking shape and finiteness (frames: -1 = any).
std::vector<Eigen::Vector3d> read_joints(const std::string& path, long frames);
// Partial observations: (T, 22) weights in [0, 1], 0 = hidden; the joints may hold NaN exactly
// where the weight is 0. Returns the joints (hidden ones as read) and the weights.
std::pair<std::vector<Eigen::Vector3d>, std::vector<double>> read_partial_joints(const std::string& joints_path,
                                                                                 const std::string& vis_path);

}  // namespace nrmf::cli
