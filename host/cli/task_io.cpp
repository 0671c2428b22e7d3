// Shared readers and writers of the task commands.
#include "host/cli/task_io.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "host/import/amass.hpp"
#include "host/import/import.hpp"
#include "host/import/smpl_model.hpp"
#include "host/io/npz.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/motion_formats.hpp"
#include "kernels/error.hpp"

namespace nrmf::cli {

Model load_model_option(const CommonOptions& o) {
  const std::string path = o.model.empty() ? shipped_model_path() : o.model;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error("no model at '" + path + "' (train one with: nrmf train --out " + path + ")");
  return load_model(path);
}

Backend open_backend(const CommonOptions& o) { return nrmf::open_backend({o.backend, o.vk_device, o.quiet}); }

BvhRig read_rig(const std::string& path, const std::string& joint_map, const InputFrameArgs& frame_args) {
  const InputFrame frame = parse_input_frame(frame_args.units, frame_args.up);
  if (lower_extension(path) != ".bvh") {
    if (!joint_map.empty()) throw Error("--map applies to BVH input, not '" + path + "'");
    return {{}, import_file(path)};
  }
  BvhRig rig;
  rig.file = bvh::read(path);
  SourceProfile p = joint_map.empty() ? detect_profile(rig.file, path) : read_joint_map(joint_map);
  if (frame.units_given) p.metres_per_unit = frame.metres_per_unit;
  if (frame.up_given) p.axes = frame.to_y_up * p.axes;
  rig.imported = import_bvh(rig.file, path, false, &p);
  // The height is measured in the profile's unit: the cure names what set it.
  InputFrame measured = frame;
  measured.metres_per_unit = p.metres_per_unit;
  check_human_body(rig.imported.motion.joint_positions(), rig.imported.motion.frames, path, measured,
                   frame.units_given    ? ""
                   : !joint_map.empty() ? "fix the map's metres_per_unit, or pass --units"
                                        : "pass --units");
  return rig;
}

Motion read_motion(const std::string& path, const std::string& joint_map, const InputFrameArgs& frame) {
  return read_rig(path, joint_map, frame).imported.motion;
}

std::string bvh_bytes(const Motion& motion, const BvhRig* rig, const RigOutOptions& options, const std::string& command) {
  if (!rig || rig->file.joints.empty()) return bvh::format(to_bvh(motion));
  const RigOutput on = onto_source_rig(rig->file, rig->imported, motion, options);
  // A canonical input's rig is the canonical body: nothing to say.
  if (rig->imported.report.profile != "canonical")
    std::fprintf(stderr, "%s: written on the input's rig (%s, %zu joints, %.0f fps); mapped joints within %.3f mm of the result\n",
                 command.c_str(), rig->imported.report.profile.c_str(), rig->file.joints.size(), rig->file.fps(),
                 on.worst_residual_m * 1000);
  return bvh::format(on.file);
}

void add_mesh_options(CLI::App* cmd, MeshArgs& m) {
  cmd->add_option("--mesh", m.mesh, "Also write the result as an SMPL-family mesh, OUT.obj with one object per frame (needs --body)");
  cmd->add_option("--body", m.body, "SMPL-family model .npz for --mesh (SMPL, SMPL+H, SMPL-X as downloaded)");
  cmd->add_option("--betas", m.betas, "Shape coefficients for --mesh (default: all 0, the mean shape)")->expected(1, 300);
}

void require_mesh(const MeshArgs& m) {
  if (m.mesh.empty()) {
    if (!m.body.empty() || !m.betas.empty()) throw Error("--body and --betas shape the --mesh output; give --mesh OUT.obj");
    return;
  }
  require_output("--mesh", m.mesh, ".obj");
  if (lower_extension(m.mesh) != ".obj") throw Error("--mesh " + m.mesh + ": the mesh is written as a Wavefront .obj");
  if (m.body.empty()) throw Error("--mesh needs --body MODEL.npz (an SMPL-family model; none can be shipped)");
  if (!is_smpl_model_path(m.body)) throw Error("--body " + m.body + ": an SMPL-family model .npz");
  cached_smpl_model(m.body);
}

std::string mesh_bytes(const Motion& motion, const MeshArgs& m, const std::string& command) {
  if (m.mesh.empty()) return "";
  const std::shared_ptr<const SmplModel> body = cached_smpl_model(m.body);
  const SmplShape shape = shape_smpl(*body, m.betas);
  return obj_bytes(motion_vertices(*body, shape, motion), body->faces,
                   command + ": " + body->kind + " mesh, " + std::to_string(motion.frames) + " frames", motion.frames);
}

void write_fit(const Motion& motion, const std::vector<Eigen::Vector3d>& joints, const FitOutputs& o, const std::string& command,
               int frames) {
  const bool out_bvh = lower_extension(o.out) == ".bvh";
  const std::string out_bytes = out_bvh ? bvh_bytes(motion, o.rig, o.rig_options, command)
                                        : npy::format(positions_array(joints, frames < 0 ? motion.frames : frames));
  const std::string canonical_bytes = o.bvh.empty() ? "" : bvh::format(to_bvh(motion));
  const std::string npz_bytes = o.npz.empty() ? "" : amass_npz_bytes(motion);
  const std::string obj = o.mesh ? mesh_bytes(motion, *o.mesh, command) : "";
  io::write_file_atomic(o.out, out_bytes);
  if (!o.bvh.empty()) io::write_file_atomic(o.bvh, canonical_bytes);
  if (!o.npz.empty()) io::write_file_atomic(o.npz, npz_bytes);
  if (!obj.empty()) io::write_file_atomic(o.mesh->mesh, obj);
}

void write_fit(const tto::TaskResult& r, const FitOutputs& o, const std::string& command) { write_fit(r.motion, r.joints, o, command); }

std::vector<Eigen::Vector3d> read_joints(const std::string& path, long frames, const InputFrameArgs& frame) {
  std::vector<Eigen::Vector3d> joints = joints_from_array(npy::read(path), frames, path);
  to_metres_y_up(joints, int(joints.size() / kCanonicalJoints), path, frame.units, frame.up);
  return joints;
}

std::pair<std::vector<Eigen::Vector3d>, std::vector<double>> read_partial_joints(const std::string& joints_path,
                                                                                 const std::string& vis_path, const InputFrameArgs& frame) {
  const npy::Array in = npy::read(joints_path);
  npy::require_shape(in, {-1, kCanonicalJoints, 3}, joints_path);
  auto out = partial_joints_from_arrays(in, joints_path, npy::read(vis_path), vis_path);
  to_metres_y_up(out.first, int(out.first.size() / kCanonicalJoints), joints_path, frame.units, frame.up);
  return out;
}

std::vector<Eigen::Vector3d> read_truth(const std::string& path, int frames, const InputFrameArgs& frame) {
  if (path.empty()) return {};
  if (lower_extension(path) != ".bvh") return read_joints(path, frames, frame);
  const Motion m = read_motion(path, "", frame);
  if (m.frames != frames)
    throw Error(path + ": the truth has " + std::to_string(m.frames) + " frames at 30 fps, the input " + std::to_string(frames));
  return m.joint_positions();
}

void finish_task(const std::string& report_dir, const tto::TaskReport& r, const Model& model, nlohmann::json& metrics,
                 const std::string& command) {
  const nlohmann::json truth = tto::report_or_score(report_dir, r, model);
  if (truth.is_null()) return;
  metrics["truth"] = truth;
  std::fprintf(stderr, "%s: against the truth, MPJPE %.2f -> %.2f mm, acceleration error %.2f -> %.2f m/s^2 (input -> result)\n",
               command.c_str(), truth["input_mpjpe_mm"].get<double>(), truth["result_mpjpe_mm"].get<double>(),
               truth["input_acc_error"].get<double>(), truth["result_acc_error"].get<double>());
}

void require_report_dir(const std::string& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    throw Error("--report: '" + dir + "' exists and is not a folder (the report is a folder of pages)");
  require_output_dir(dir);
}

}  // namespace nrmf::cli
