// `--report DIR` pages and plots of the tasks (host/cli/task_report.hpp).
#include "host/cli/task_report.hpp"

#include <filesystem>

#include "host/cli/cli.hpp"
#include "host/model/backend.hpp"
#include "host/model/scoring.hpp"
#include "host/io/text_file.hpp"
#include "host/report/motion_metrics.hpp"
#include "host/report/plots.hpp"
#include "kernels/error.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf::cli {

void create_report_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("cannot create report folder '" + dir + "': " + ec.message());
}

void require_report_dir(const std::string& dir) {
  if (dir.empty()) return;
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    throw Error("--report: '" + dir + "' exists and is not a folder (the report is a folder of pages)");
  require_output_dir(dir);
}

report::Track motion_track(const std::string& name, const std::string& color, const Motion& m) {
  report::Track t{name, color, std::vector<Eigen::Vector3d>(m.local.size()), std::vector<Quatd>(m.local.size())};
  forward_kinematics(m.skeleton, m.frames, m.root.data(), m.local.data(), t.joints.data(), t.rotations.data());
  return t;
}

void write_task_report(const std::string& dir, const std::string& title, const std::vector<report::Track>& tracks, const Model& model,
                       const Motion& result, const ReportExtras& extras) {
  create_report_dir(dir);
  report::Scene scene = report::body_scene(canonical_body(), title, "nrmf " + title + ": the input and the result.", tracks);
  if (result.frames * result.joints() == int(scene.tracks.back().joints.size()))
    scene.tracks.back().rotations = motion_track("", "", result).rotations;
  scene.marks = extras.marks;
  if (extras.camera) scene.has_camera = true, scene.camera = report::camera_view(*extras.camera, extras.keypoints);
  if (extras.scene) scene.surface = scene_surface_points(*extras.scene);
  io::write_file_atomic(dir + "/view.html", report::viewer_html(scene));
  io::write_file_atomic(dir + "/change.svg",
                        report::line_plot(title + ": how far each frame moved", "frame", "mm",
                                          {{"mean joint distance, input to result", "#4e79a7",
                                            report::frame_errors_mm(tracks.front().joints, tracks.back().joints, kCanonicalJoints)}}));
  const FrameScores f = score_motion(model, cpu_field_set(model), result);
  io::write_file_atomic(dir + "/fields.svg",
                        report::line_plot(title + ": field values of the result", "frame", "f",
                                          {{"pose", "#4e79a7", {f.pose.begin(), f.pose.end()}},
                                           {"velocity", "#f28e2b", {f.velocity.begin(), f.velocity.end()}},
                                           {"acceleration", "#59a14f", {f.acceleration.begin(), f.acceleration.end()}}}));
}

}  // namespace nrmf::cli
