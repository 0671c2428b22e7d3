// What the task commands share (DESIGN §4): the model option, the backend of the common options,
// reading joints and partial observations with their checks, writing a fit atomically.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "host/cli/cli.hpp"
#include "host/import/rig_out.hpp"
#include "host/model/backend.hpp"
#include "host/model/model.hpp"
#include "host/motion/input_frame.hpp"
#include "host/tto/task_report.hpp"
#include "host/tto/task_result.hpp"

namespace nrmf::cli {

// --backend and --vk-device of the common options.
Backend open_backend(const CommonOptions& o);

// A BVH read with its rig kept, so a result can be written back onto it (docs/import.md).
struct BvhRig {
  bvh::File file;
  Imported imported;
};
// A .bvh (through `joint_map` when set; --units and --up replace its profile's unit and turn its
// axes) or an AMASS .npz on the canonical body (no rig then). A BVH body that is not a human in
// metres with Y up is refused with the likely cause (check_human_body).
BvhRig read_rig(const std::string& path, const std::string& joint_map, const InputFrameArgs& frame = {});
// The motion of read_rig alone.
Motion read_motion(const std::string& path, const std::string& joint_map, const InputFrameArgs& frame = {});

// Where a result goes: `out` as joints .npy (T,22,3) or as a BVH, on `rig` when one is given (else
// the canonical body); `bvh` a canonical BVH and `npz` an AMASS-style .npz when their paths are set.
// --mesh OUT.obj with --body MODEL.npz and --betas: the result skinned on an SMPL-family body,
// one OBJ object per frame (docs/benchmarks.md "Bodies").
struct MeshArgs {
  std::string mesh, body;
  std::vector<double> betas;
};
void add_mesh_options(CLI::App* cmd, MeshArgs& m);
// Before any work: --mesh ends in .obj, and --body is a readable model when --mesh is given.
void require_mesh(const MeshArgs& m);
// The OBJ of `motion` (empty when --mesh was not given).
std::string mesh_bytes(const Motion& motion, const MeshArgs& m, const std::string& command);

struct FitOutputs {
  std::string out, bvh, npz;
  const BvhRig* rig = nullptr;
  RigOutOptions rig_options;
  const MeshArgs* mesh = nullptr;
};
// Formats every output before any is written; says on stderr how far the rig's mapped joints lie
// from the result (`command` names the line).
// joints: frames x 22 for the .npy (frames: -1 = the motion's).
void write_fit(const Motion& motion, const std::vector<Eigen::Vector3d>& joints, const FitOutputs& o, const std::string& command,
               int frames = -1);
void write_fit(const tto::TaskResult& r, const FitOutputs& o, const std::string& command);
// `motion` as a BVH: on the rig (with its residual said on stderr) or canonical.
std::string bvh_bytes(const Motion& motion, const BvhRig* rig, const RigOutOptions& options, const std::string& command);
// Reads a (T,22,3) joints array, checking shape and finiteness (frames: -1 = any), converted by
// --units and --up and checked to be a human body in metres with Y up.
std::vector<Eigen::Vector3d> read_joints(const std::string& path, long frames, const InputFrameArgs& frame = {});
// Partial observations: (T, 22) weights in [0, 1], 0 = hidden; the joints may hold NaN exactly
// where the weight is 0. Returns the joints (hidden ones as read) and the weights.
std::pair<std::vector<Eigen::Vector3d>, std::vector<double>> read_partial_joints(const std::string& joints_path,
                                                                                 const std::string& vis_path,
                                                                                 const InputFrameArgs& frame = {});

// --truth: joints .npy or a BVH (canonical, CMU, Bandai) of `frames` frames; empty path: none.
std::vector<Eigen::Vector3d> read_truth(const std::string& path, int frames, const InputFrameArgs& frame);
// After a task's outputs: its report folder when asked, and its scores against the truth when one
// was given (into `metrics` and one line on stderr).
void finish_task(const std::string& report_dir, const tto::TaskReport& r, const Model& model, nlohmann::json& metrics,
                 const std::string& command);
// Before any work: a --report path that is a file, or whose parent is missing, is refused.
void require_report_dir(const std::string& dir);

}  // namespace nrmf::cli
