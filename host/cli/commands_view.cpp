// `nrmf view FILE... --out VIEW.html`: any motions (BVH nrmf reads, or joints .npy
// (T,22,3)) in one offline viewer page, side by side or overlaid, optionally in a scene.
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "host/cli/cli.hpp"
#include "host/cli/task_io.hpp"
#include "host/tto/task_report.hpp"
#include "host/import/import.hpp"
#include "host/io/npy.hpp"
#include "host/io/scene_sdf.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/motion_formats.hpp"
#include "host/report/viewer.hpp"
#include "kernels/error.hpp"

namespace nrmf::cli {

namespace {

struct ViewArgs {
  std::vector<std::string> in;
  std::string out, title = "nrmf view", map, scene;
  InputFrameArgs frame;
  bool overlay = false;
};

// Joints .npy carry positions only (one motion (T,22,3), or generate's K motions (K,T,22,3)); a
// BVH also gives the rotations for the bone axes.
std::vector<report::Track> tracks_of(const std::string& path, const ViewArgs& a, size_t first_color) {
  const std::string name = std::filesystem::path(path).stem().string();
  if (std::filesystem::path(path).extension() != ".npy")
    return {tto::motion_track(name, report::track_color(first_color), read_motion(path, a.map, a.frame))};
  const npy::Array arr = npy::read(path);
  if (arr.shape.size() != 4) return {{name, report::track_color(first_color), read_joints(path, -1, a.frame), {}}};
  npy::require_shape(arr, {-1, -1, kCanonicalJoints, 3}, path);
  std::vector<report::Track> out;
  const size_t per = size_t(arr.shape[1]) * kCanonicalJoints * 3;
  for (long k = 0; k < arr.shape[0]; ++k) {
    npy::Array one;
    one.shape = {arr.shape[1], kCanonicalJoints, 3};
    one.data.assign(arr.data.begin() + ptrdiff_t(size_t(k) * per), arr.data.begin() + ptrdiff_t(size_t(k + 1) * per));
    std::vector<Eigen::Vector3d> joints = joints_from_array(one, -1, path + " motion " + std::to_string(k));
    to_metres_y_up(joints, int(arr.shape[1]), path, a.frame.units, a.frame.up);
    out.push_back({name + " " + std::to_string(k), report::track_color(first_color + size_t(k)), std::move(joints), {}});
  }
  return out;
}

void run_view(const ViewArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_output("--out", a.out, ".html");
  std::vector<report::Track> tracks;
  size_t frames = SIZE_MAX;
  for (const std::string& in : a.in)
    for (report::Track& t : tracks_of(in, a, tracks.size())) {
      if (t.joints.empty()) throw Error(in + ": no frames to show");
      frames = std::min(frames, t.joints.size() / kCanonicalJoints);
      tracks.push_back(std::move(t));
    }
  std::string note = std::to_string(tracks.size()) + (tracks.size() == 1 ? " motion" : " motions");
  for (auto& t : tracks)
    if (t.joints.size() / kCanonicalJoints > frames) {
      note += "; " + t.name + " cut to " + std::to_string(frames) + " frames, the shortest input's";
      t.joints.resize(frames * kCanonicalJoints);
      if (!t.rotations.empty()) t.rotations.resize(frames * kCanonicalJoints);
    }
  report::Scene scene = report::body_scene(canonical_body(), a.title, note + ".", std::move(tracks));
  scene.side_by_side = !a.overlay && scene.tracks.size() > 1;
  if (!a.scene.empty()) scene.surface = scene_surface_points(read_scene(a.scene));
  io::write_file_atomic(a.out, report::viewer_html(scene));
  std::fprintf(stderr, "nrmf view: %zu motion%s, %zu frames -> %s\n", scene.tracks.size(), scene.tracks.size() == 1 ? "" : "s", frames,
               a.out.c_str());
}

}  // namespace

void register_view(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* c = app.add_subcommand("view", "Write an offline viewer page for motions (BVH or joints .npy), side by side or overlaid");
  c->add_option("files", a->in, "Motions: BVH (canonical, CMU, Bandai, or --map), joints .npy (T,22,3), or generate's (K,T,22,3)")
      ->required();
  c->add_option("--out", a->out, "Viewer page to write (.html)")->required();
  c->add_option("--title", a->title, "Page title")->capture_default_str();
  c->add_flag("--overlay", a->overlay, "Draw the motions on top of each other (default: side by side)");
  add_map_option(c, a->map);
  add_input_frame_options(c, a->frame);
  c->add_option("--scene", a->scene, "Also draw a scene's surface (PROX format: SCENE.json beside SCENE_sdf.npy)");
  add_common_options(c, o);
  c->callback([a, &o] { run_view(*a, o); });
}

}  // namespace nrmf::cli
