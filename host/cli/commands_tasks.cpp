// The task commands `nrmf denoise`, `inbetween`, `fit2d` and `generate` (DESIGN §4): read and
// check the inputs, run the task on the chosen backend, write outputs atomically and metrics.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "host/cli/batch.hpp"
#include "host/cli/cli.hpp"
#include "host/cli/progress.hpp"
#include "host/cli/task_io.hpp"
#include "host/tto/task_report.hpp"
#include "host/import/amass.hpp"
#include "host/import/import.hpp"
#include "host/import/resample.hpp"
#include "host/io/camera.hpp"
#include "host/io/scene_sdf.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/motion_formats.hpp"
#include "host/tto/denoise.hpp"
#include "host/tto/fit2d.hpp"
#include "host/tto/generate.hpp"
#include "host/tto/inbetween.hpp"
#include "kernels/error.hpp"

namespace nrmf::cli {

namespace {

struct DenoiseArgs {
  std::string in, out, bvh, npz, report, visibility, scene, map, truth;
  MeshArgs mesh;
  InputFrameArgs frame;
  double fps = kInternalFps;  // of a joints .npy
  std::string priors = tto::Priors().without("library").to_string();
  bool force = false, keep_scale = false;
};

void run_denoise(const DenoiseArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_report_dir(a.report);
  require_output("--out", a.out, std::vector<std::string>{".npy", ".bvh"});
  if (!a.bvh.empty()) require_output("--bvh", a.bvh, ".bvh");
  if (!a.npz.empty()) require_output("--npz", a.npz, ".npz");
  require_mesh(a.mesh);
  const auto t0 = std::chrono::steady_clock::now();
  const Model model = load_model_option(o);
  std::vector<Eigen::Vector3d> y;
  tto::DenoiseOptions opt;
  opt.priors.use = tto::parse_priors(a.priors);
  opt.normalise_body_scale = !a.keep_scale;
  // A motion file: its joints are the observation and its rig's bones are known, so they are
  // held (the result then lies on the rig exactly).
  const bool motion_in = lower_extension(a.in) == ".bvh";
  BvhRig rig;
  if (motion_in) {
    if (!a.visibility.empty()) throw Error("--visibility goes with joints .npy input, not a motion file");
    rig = read_rig(a.in, a.map, a.frame);
    const Motion& m = rig.imported.motion;
    y = m.joint_positions();
    opt.bones = m.skeleton.bone_lengths();
    opt.rest_offsets = m.skeleton.offsets;
    opt.fit_rest = false;
    opt.lr_bone = 0;
  } else if (!a.map.empty()) {
    throw Error("--map applies to BVH input, not '" + a.in + "'");
  } else if (a.visibility.empty()) {
    y = read_joints(a.in, -1, a.frame);
  } else {
    std::tie(y, opt.visibility) = read_partial_joints(a.in, a.visibility, a.frame);
  }
  if (motion_in && a.fps != kInternalFps) throw Error("--fps applies to joints .npy; a BVH carries its own frame rate");
  // Joints at another rate are taken to 30 fps (and the joints written back at theirs).
  const int frames_in = int(y.size() / kCanonicalJoints);
  const std::vector<Eigen::Vector3d> truth =
      resample_joints(read_truth(a.truth, frames_in, a.frame), frames_in, kCanonicalJoints, a.fps, kInternalFps);
  const int T = resample_joints(y, opt.visibility, frames_in, kCanonicalJoints, a.fps, kInternalFps);
  if (T < 3) throw Error(a.in + ": denoising needs at least 3 frames at 30 fps, found " + std::to_string(T));
  SceneSdf scene;
  if (!a.scene.empty()) scene = read_scene(a.scene), opt.scene.scene = &scene;
  const auto t1 = std::chrono::steady_clock::now();
  const Backend backend = open_backend(o);
  const FieldSet fields = backend.fields(model);
  Progress progress("nrmf denoise", opt.stage1_iterations + opt.stage2_iterations, "iterations");
  opt.progress = [&](int done, int) { progress.update(done); };
  const tto::TaskResult r = tto::denoise(model, fields, y, T, opt);
  progress.finish();
  const std::vector<Eigen::Vector3d> joints_out = resample_joints(r.joints, T, kCanonicalJoints, kInternalFps, a.fps, frames_in);
  write_fit(r.motion, joints_out, {a.out, a.bvh, a.npz, motion_in ? &rig : nullptr, {}, &a.mesh}, "nrmf denoise", frames_in);
  std::fprintf(stderr, "nrmf denoise: %d frames in %.2f s (init %.2f, stage I %.2f, stage II %.2f)\n", T,
               r.seconds_init + r.seconds_stage1 + r.seconds_stage2, r.seconds_init, r.seconds_stage1, r.seconds_stage2);
  nlohmann::json metrics = {{"command", "denoise"},
                            {"frames", T},
                            {"scene", a.scene},
                            {"priors", opt.priors.use.to_string()},
                            {"energy_initial", r.energy_initial},
                            {"energy_final", r.energy_final},
                            {"stages", tto::stages_json(r.stages)},
                            {"timings_s",
                             {{"load", std::chrono::duration<double>(t1 - t0).count()},
                              {"init", r.seconds_init},
                              {"stage1", r.seconds_stage1},
                              {"stage2", r.seconds_stage2}}}};
  metrics.update(tto::stages_summary(r.stages));
  std::vector<Eigen::Vector3d> shown = y;  // hidden joints are drawn where the fit put them
  for (size_t i = 0; i < shown.size(); ++i)
    if (!opt.visibility.empty() && opt.visibility[i] <= 0) shown[i] = r.joints[i];
  tto::TaskReport rep{"denoise", o.command_line, {{"input", "#e15759", shown}, {"denoised", "#4e79a7", r.joints}},
                      r.motion,  metrics,        truth};
  rep.scene = opt.scene.scene;
  finish_task(a.report, rep, model, metrics, "nrmf denoise");
  write_metrics(o, metrics);
}

struct InbetweenArgs {
  std::string in, gap, out, joints, npz, report, map, truth, method = "nrmf";
  MeshArgs mesh;
  InputFrameArgs frame;
  std::string priors = tto::Priors().to_string();
  std::string library;
  int library_k = tto::PriorOptions().library_k;
  bool force = false;
  std::shared_ptr<const MotionLibrary> loaded;  // --library or the model's, read once for a batch run
};

// --library: every motion file of a folder or glob, as joint positions.
std::shared_ptr<const MotionLibrary> load_library(const std::string& path) {
  const std::vector<std::string> files = expand_inputs(path, {".bvh", ".npz"});
  if (files.empty()) throw Error("--library: no .bvh or .npz motion in '" + path + "'");
  MotionClips clips;
  for (const std::string& f : files) clips.push_back(import_file(f).motion.joint_positions());
  return std::make_shared<MotionLibrary>(std::move(clips));
}

void run_inbetween(const InbetweenArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_report_dir(a.report);
  require_output("--out", a.out, ".bvh");
  if (!a.joints.empty()) require_output("--joints", a.joints, ".npy");
  if (!a.npz.empty()) require_output("--npz", a.npz, ".npz");
  require_mesh(a.mesh);
  int start = 0, end = 0;
  char extra = 0;
  if (std::sscanf(a.gap.c_str(), "%d:%d%c", &start, &end, &extra) != 2) throw Error("--gap must be START:END, found '" + a.gap + "'");
  const auto t0 = std::chrono::steady_clock::now();
  const BvhRig rig = read_rig(a.in, a.map, a.frame);
  const Motion& m = rig.imported.motion;
  // Input errors first: opening the backend may print a notice, and an error must stand alone.
  tto::check_gap(m, start, end);
  const tto::Priors priors = tto::parse_priors(a.priors);
  if (!a.library.empty() && a.method != "nrmf") throw Error("--library needs --method nrmf");
  if (!a.library.empty() && !priors.has("library")) throw Error("--library needs library in --priors");
  const std::shared_ptr<const MotionLibrary> library = a.loaded || a.library.empty() ? a.loaded : load_library(a.library);
  const std::vector<Eigen::Vector3d> truth = read_truth(a.truth, m.frames, a.frame);
  // The baselines need no model, unless the report scores their result.
  const Model model = a.method == "nrmf" || !a.report.empty() ? load_model_option(o) : Model{};
  const auto t1 = std::chrono::steady_clock::now();
  const Backend backend = open_backend(o);
  tto::InbetweenOptions opt;
  opt.priors.use = priors;
  opt.priors.library = library.get();
  opt.priors.library_k = a.library_k;
  Progress progress("nrmf inbetween", opt.iterations, "iterations");
  opt.progress = [&](int done, int) { progress.update(done); };
  std::vector<tto::StageReport> stages;
  Motion out;
  if (a.method == "slerp") {
    out = tto::slerp_inbetween(m, start, end);
  } else if (a.method == "hold") {
    out = tto::hold_inbetween(m, start, end);
  } else {
    tto::TaskResult r = tto::nrmf_inbetween(model, backend.fields(model), m, start, end, opt);
    out = std::move(r.motion);
    stages = r.stages;
  }
  progress.finish();
  const auto t2 = std::chrono::steady_clock::now();
  // On the input's rig the known frames stay the file's own, at its own rate.
  RigOutOptions on_rig;
  on_rig.changed_from = start - 1;
  on_rig.changed_to = end;
  const std::string out_bytes = bvh_bytes(out, &rig, on_rig, "nrmf inbetween");
  const std::string npy_bytes = a.joints.empty() ? "" : npy::format(positions_array(out));
  const std::string npz_bytes = a.npz.empty() ? "" : amass_npz_bytes(out);
  const std::string obj = mesh_bytes(out, a.mesh, "nrmf inbetween");
  io::write_file_atomic(a.out, out_bytes);
  if (!a.joints.empty()) io::write_file_atomic(a.joints, npy_bytes);
  if (!a.npz.empty()) io::write_file_atomic(a.npz, npz_bytes);
  if (!obj.empty()) io::write_file_atomic(a.mesh.mesh, obj);
  std::fprintf(stderr, "nrmf inbetween: frames %d..%d of %d filled by %s in %.2f s\n", start, end - 1, m.frames, a.method.c_str(),
               std::chrono::duration<double>(t2 - t1).count());
  nlohmann::json metrics = {
      {"command", "inbetween"},
      {"frames", m.frames},
      {"priors", priors.to_string()},
      {"gap", {start, end}},
      {"method", a.method},
      {"stages", tto::stages_json(stages)},
      {"timings_s",
       {{"load", std::chrono::duration<double>(t1 - t0).count()}, {"inbetween", std::chrono::duration<double>(t2 - t1).count()}}}};
  metrics.update(tto::stages_summary(stages));
  tto::TaskReport rep{"inbetween",
                      o.command_line,
                      {{"input (gap frames as given)", "#e15759", m.joint_positions()}, {"filled", "#4e79a7", out.joint_positions()}},
                      out,
                      metrics,
                      truth,
                      {{start, end}}};
  finish_task(a.report, rep, model, metrics, "nrmf inbetween");
  write_metrics(o, metrics);
}

struct GenerateArgs {
  int frames = 120, count = 1;
  std::string out, bvh_prefix, npz, from, map, report, sampler = "integrator";
  MeshArgs mesh;
  InputFrameArgs frame;
};

// OUT.ext for one output, OUT0.ext, OUT1.ext, ... for several.
std::string numbered(const std::string& path, int k, int count) {
  if (count == 1) return path;
  const std::string ext = std::filesystem::path(path).extension().string();
  return path.substr(0, path.size() - ext.size()) + std::to_string(k) + ext;
}

void run_generate(const GenerateArgs& a, const CommonOptions& given) {
  // Without --seed every run draws anew (a sampler that repeats itself unasked is a surprise),
  // and says which seed repeats it.
  CommonOptions o = given;
  if (!o.seed_given) o.seed = uint64_t(std::chrono::system_clock::now().time_since_epoch().count()) % 1000000007ull;
  apply_common_options(o);
  require_report_dir(a.report);
  require_output("--out", a.out, std::vector<std::string>{".npy", ".bvh"});
  if (!a.bvh_prefix.empty()) require_output_dir(a.bvh_prefix + "0.bvh");
  if (!a.npz.empty()) require_output("--npz", a.npz, ".npz");
  require_mesh(a.mesh);
  if (a.frames < 2 || a.count < 1) throw Error("--frames must be at least 2 and --count at least 1");
  if (!a.map.empty() && a.from.empty()) throw Error("--map applies to the --from motion; there is none");
  const tto::Sampler sampler = tto::parse_sampler(a.sampler);
  const auto t0 = std::chrono::steady_clock::now();
  BvhRig rig;
  if (!a.from.empty()) {
    rig = read_rig(a.from, a.map, a.frame);
    if (rig.imported.motion.frames < 2) throw Error(a.from + ": a start motion needs at least 2 frames");
  }
  const Motion& from = rig.imported.motion;
  const Model model = load_model_option(o);
  const Backend backend = open_backend(o);
  const FieldSet fields = backend.fields(model);
  Progress progress("nrmf generate", a.count, "motions");
  const std::vector<Motion> motions = tto::generate_motions(
      model, fields, a.frames, a.count, o.seed, a.from.empty() ? nullptr : &from, [&](int done) { progress.update(done); }, sampler);
  progress.finish();
  if (lower_extension(a.out) == ".bvh") {
    // Each motion on the --from file's rig (the rig's own bone lengths), or canonical.
    RigOutOptions own;
    own.new_motion = true;
    std::vector<std::string> bytes;
    for (const Motion& m : motions) bytes.push_back(bvh_bytes(m, a.from.empty() ? nullptr : &rig, own, "nrmf generate"));
    for (int k = 0; k < a.count; ++k) io::write_file_atomic(numbered(a.out, k, a.count), bytes[size_t(k)]);
  } else {
    npy::Array out;
    out.shape = {a.count, a.frames, kCanonicalJoints, 3};
    for (const Motion& m : motions)
      for (const auto& p : m.joint_positions()) out.data.insert(out.data.end(), {p.x(), p.y(), p.z()});
    io::write_file_atomic(a.out, npy::format(out));
  }
  if (!a.bvh_prefix.empty())
    for (int k = 0; k < a.count; ++k) bvh::write(to_bvh(motions[size_t(k)]), a.bvh_prefix + std::to_string(k) + ".bvh");
  if (!a.report.empty()) {
    tto::create_report_dir(a.report);
    std::vector<report::Track> tracks;
    for (int k = 0; k < a.count; ++k)
      tracks.push_back({"motion " + std::to_string(k), report::track_color(size_t(k)), motions[size_t(k)].joint_positions()});
    report::Scene scene = report::body_scene(model.skeleton, "nrmf generate",
                                             std::to_string(a.count) + " motions of " + std::to_string(a.frames) +
                                                 " frames rolled out by the RMF-Integrator (seed " + std::to_string(o.seed) + ").",
                                             std::move(tracks));
    scene.side_by_side = a.count > 1;
    io::write_file_atomic(a.report + "/view.html", report::viewer_html(scene));
  }
  if (!a.npz.empty())
    for (int k = 0; k < a.count; ++k) io::write_file_atomic(numbered(a.npz, k, a.count), amass_npz_bytes(motions[size_t(k)]));
  if (!a.mesh.mesh.empty())
    for (int k = 0; k < a.count; ++k)
      io::write_file_atomic(numbered(a.mesh.mesh, k, a.count), mesh_bytes(motions[size_t(k)], a.mesh, "nrmf generate"));
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string drawn =
      o.seed_given ? "" : " (seed " + std::to_string(o.seed) + " drawn: pass --seed " + std::to_string(o.seed) + " to repeat it)";
  std::fprintf(stderr, "nrmf generate: %d motions of %d frames in %.2f s%s\n", a.count, a.frames, sec, drawn.c_str());
  write_metrics(o, {{"command", "generate"}, {"count", a.count}, {"frames", a.frames}, {"timings_s", {{"total", sec}}}});
}

struct Fit2dArgs {
  std::string keypoints, camera, init, out, bvh, npz, report, bones, scene, map, truth, keypoint_format = "auto";
  MeshArgs mesh;
  InputFrameArgs frame;       // of --init and --bones
  double fps = kInternalFps;  // of the keypoints (and --init, --truth)
  double height = 0;
  std::string priors = tto::Priors().without("library").to_string();
  bool force = false;
};

void run_fit2d(const Fit2dArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_report_dir(a.report);
  require_output("--out", a.out, std::vector<std::string>{".npy", ".bvh"});
  if (!a.map.empty() && lower_extension(a.bones) != ".bvh") throw Error("--map applies to a --bones BVH");
  if (!a.bvh.empty()) require_output("--bvh", a.bvh, ".bvh");
  if (!a.npz.empty()) require_output("--npz", a.npz, ".npz");
  require_mesh(a.mesh);
  const auto t0 = std::chrono::steady_clock::now();
  const Model model = load_model_option(o);
  const Camera cam = read_camera(a.camera);
  const npy::Array kp = npy::read(a.keypoints);
  std::vector<double> kp_clean = tto::checked_keypoints(kp, a.keypoints, parse_keypoint_format(a.keypoint_format));
  const int frames_in = int(kp.shape[0]);
  // Keypoints at another rate go to 30 fps: (u, v) by LERP, a confidence as the smaller of its
  // two neighbours' (a missing keypoint stays missing beside it); the joints come back at theirs.
  std::vector<Eigen::Vector3d> uv(size_t(frames_in) * kCanonicalJoints);
  std::vector<double> conf(uv.size());
  for (size_t i = 0; i < uv.size(); ++i) uv[i] = {kp_clean[3 * i], kp_clean[3 * i + 1], 0.0}, conf[i] = kp_clean[3 * i + 2];
  const int T = resample_joints(uv, conf, frames_in, kCanonicalJoints, a.fps, kInternalFps);
  if (T < 3) throw Error(a.keypoints + ": fitting needs at least 3 frames at 30 fps, found " + std::to_string(T));
  kp_clean.resize(uv.size() * 3);
  for (size_t i = 0; i < uv.size(); ++i) kp_clean[3 * i] = uv[i].x(), kp_clean[3 * i + 1] = uv[i].y(), kp_clean[3 * i + 2] = conf[i];
  auto at30 = [&](std::vector<Eigen::Vector3d> x) {
    return resample_joints(std::move(x), frames_in, kCanonicalJoints, a.fps, kInternalFps);
  };
  tto::Fit2dOptions opt;
  opt.priors.use = tto::parse_priors(a.priors);
  // The body's scale, which 2-D keypoints cannot give: a height, or the bones of another body.
  Skeleton other;
  BvhRig rig;
  if (!a.bones.empty()) {
    if (std::filesystem::path(a.bones).extension() == ".h5") {
      other = load_model(a.bones).skeleton;
    } else {
      rig = read_rig(a.bones, a.map, a.frame);
      other = rig.imported.motion.skeleton;
    }
  }
  const std::vector<Eigen::Vector3d> init =
      tto::fit2d_start(model.skeleton, a.height, a.bones.empty() ? nullptr : &other, a.bones, cam, kp_clean, T,
                       a.init.empty() ? std::vector<Eigen::Vector3d>{} : at30(read_joints(a.init, frames_in, a.frame)), opt);
  const std::vector<Eigen::Vector3d> truth = at30(read_truth(a.truth, frames_in, a.frame));
  SceneSdf scene;
  if (!a.scene.empty()) scene = read_scene(a.scene), opt.scene.scene = &scene;
  const auto t1 = std::chrono::steady_clock::now();
  const Backend backend = open_backend(o);
  const FieldSet fields = backend.fields(model);
  Progress progress("nrmf fit2d", opt.iterations, "iterations");
  opt.progress = [&](int done, int) { progress.update(done); };
  const tto::TaskResult r = tto::fit2d(model, fields, cam, kp_clean, init, T, opt);
  progress.finish();
  RigOutOptions own;
  own.new_motion = true;
  const std::vector<Eigen::Vector3d> joints_out = resample_joints(r.joints, T, kCanonicalJoints, kInternalFps, a.fps, frames_in);
  write_fit(r.motion, joints_out, {a.out, a.bvh, a.npz, rig.file.joints.empty() ? nullptr : &rig, own, &a.mesh}, "nrmf fit2d", frames_in);
  std::fprintf(stderr, "nrmf fit2d: %d frames in %.2f s\n", T, r.seconds_init + r.seconds_stage1);
  nlohmann::json metrics = {
      {"command", "fit2d"},
      {"frames", T},
      {"priors", opt.priors.use.to_string()},
      {"scene", a.scene},
      {"stages", tto::stages_json(r.stages)},
      {"energy_initial", r.energy_initial},
      {"energy_final", r.energy_final},
      {"timings_s", {{"load", std::chrono::duration<double>(t1 - t0).count()}, {"init", r.seconds_init}, {"optimise", r.seconds_stage1}}}};
  metrics.update(tto::stages_summary(r.stages));
  tto::TaskReport rep{"fit2d",  o.command_line, {{"initial estimate", "#e15759", init}, {"fitted", "#4e79a7", r.joints}},
                      r.motion, metrics,        truth};
  rep.camera = &cam;
  rep.keypoints = kp_clean;
  rep.scene = opt.scene.scene;
  finish_task(a.report, rep, model, metrics, "nrmf fit2d");
  write_metrics(o, metrics);
}

const char* const kReportHelp =
    "Also write a report folder: index.html (the run's numbers, its stages, links), view.html (input beside result), change.svg, "
    "fields.svg, report.json (error.svg with --truth)";
const char* const kTruthHelp =
    "Ground truth to score against (joints .npy (T,22,3) or a BVH of the same frames): MPJPE and acceleration error of input and result "
    "in the metrics, on stderr and in the report";

// --priors is checked while the flags are parsed, so a bad list is a usage error (exit 2).
const CLI::Validator kPriorsList(
    [](std::string& v) {
      try {
        tto::parse_priors(v);
        return std::string();
      } catch (const Error& e) {
        return std::string(e.what());
      }
    },
    "LIST");

}  // namespace

void register_fit2d(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<Fit2dArgs>();
  CLI::App* c = app.add_subcommand("fit2d", "2-D keypoints (T,22,3: u, v, confidence) + camera -> 3-D joints (T,22,3)");
  c->add_option("--keypoints", a->keypoints,
                "Keypoints .npy (T,K,3) as u, v, confidence (0 = missing) or (T,K,2); K as --keypoint-format says")
      ->required();
  c->add_option("--keypoint-format", a->keypoint_format,
                "auto (by K), canonical (22), body25 (OpenPose BODY_25), coco18 (OpenPose COCO-18, 3DPW) or coco17 (COCO)")
      ->capture_default_str();
  c->add_option("--camera", a->camera, "CAM.json: fx, fy, cx, cy, width, height, R (3x3), t (3); x_c = R X + t")->required();
  c->add_option("--init", a->init, "Per-frame 3-D estimate .npy (T,22,3) to start from (else a start from the keypoints alone)");
  CLI::Option* height = c->add_option("--height", a->height,
                                      "Body height in metres, head joint to foot joints in the rest pose (fixes the scale 2-D keypoints "
                                      "cannot give; else the model's body)")
                            ->check(CLI::Range(0.3, 3.0));
  c->add_option("--bones", a->bones,
                "Take the bone lengths from this body: a BVH nrmf reads (--map for another skeleton), or a model .h5 (fixes the "
                "body's scale)")
      ->excludes(height);
  add_map_option(c, a->map);
  add_input_frame_options(c, a->frame);
  c->add_option("--fps", a->fps,
                "Frame rate of the keypoints (and --init, --truth; default 30): taken to 30 fps for the fit, the joints written back "
                "at this rate")
      ->check(CLI::Range(1.0, 1000.0));
  c->add_option("--out", a->out, "Fitted joints .npy (T,22,3), or OUT.bvh: on the --bones BVH's own rig when there is one, else canonical")
      ->required();
  c->add_option("--bvh", a->bvh, "Also write the fitted motion as a canonical BVH (a folder in batch runs)");
  c->add_option("--npz", a->npz,
                "Also write the fitted motion as an AMASS-style .npz (root_orient, pose_body, trans; a folder in batch runs)");
  add_mesh_options(c, a->mesh);
  c->add_option("--priors", a->priors, tto::priors_help())->check(kPriorsList)->capture_default_str();
  c->add_option("--report", a->report, kReportHelp);
  c->add_option("--truth", a->truth, kTruthHelp);
  c->add_option("--scene", a->scene,
                "A scene to fit in (PROX format: SCENE.json with min, max, dim beside SCENE_sdf.npy): the body stays out of it, feet that "
                "start near a surface stay on it");
  c->add_flag("--force", a->force, "Batch runs: redo inputs whose output exists");
  add_common_options(c, o);
  c->callback([a, &o] {
    if (!is_batch_input(a->keypoints)) return run_fit2d(*a, o);
    if (!a->bvh.empty()) std::filesystem::create_directories(a->bvh);
    if (!a->npz.empty()) std::filesystem::create_directories(a->npz);
    // Per keypoint file X.npy: --init and --camera may be folders holding X.npy and X.json.
    run_batch("fit2d", a->keypoints, a->out, {".npy"}, ".npy", a->force, o,
              [a](const std::string& in, const std::string& out, const CommonOptions& each) {
                Fit2dArgs b = *a;
                const std::string s = stem_of(in);
                b.keypoints = in, b.out = out;
                if (std::filesystem::is_directory(a->init)) b.init = a->init + "/" + s + ".npy";
                if (std::filesystem::is_directory(a->camera)) b.camera = a->camera + "/" + s + ".json";
                if (!a->bvh.empty()) b.bvh = a->bvh + "/" + s + ".bvh";
                if (!a->npz.empty()) b.npz = a->npz + "/" + s + ".npz";
                if (!a->report.empty()) b.report = a->report + "/" + s;
                run_fit2d(b, each);
              });
  });
}

void register_generate(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<GenerateArgs>();
  CLI::App* c = app.add_subcommand("generate", "Roll out K motions of N frames from random plausible states (RMF-Integrator)");
  c->add_option("--frames", a->frames, "Frames per motion (30 fps)")->capture_default_str()->check(CLI::Range(2, 10000000));
  c->add_option("--count", a->count, "Number of motions")->capture_default_str()->check(CLI::Range(1, 10000000));
  c->add_option("--out", a->out,
                "Joint positions (K,N,22,3) .npy, or OUT.bvh (OUT0.bvh, OUT1.bvh, ... for several): on the --from BVH's own rig when "
                "there is one, else canonical")
      ->required();
  c->add_option("--bvh-prefix", a->bvh_prefix, "Also write PREFIX0.bvh, PREFIX1.bvh, ...");
  c->add_option("--npz", a->npz, "Also write AMASS-style .npz (SMPL axis-angles): OUT.npz, or OUT0.npz, OUT1.npz, ... for several");
  add_mesh_options(c, a->mesh);
  c->add_option("--report", a->report, "Also write a report folder with view.html, every motion side by side");
  c->add_option("--sampler", a->sampler,
                "integrator: the RMF-Integrator's rollout of the per-frame fields; langevin: annealed Langevin sampling of the "
                "trajectory field; score: annealed sampling of the window denoiser; for both the skeleton fitted to the sample")
      ->capture_default_str();
  c->add_option("--from", a->from,
                "Start from states of a real motion (canonical, CMU or Bandai BVH, another skeleton with --map): motion k "
                "continues its frame k (F-2)/K, root held there");
  add_map_option(c, a->map);
  add_input_frame_options(c, a->frame);
  add_common_options(c, o);
  c->callback([a, &o] { run_generate(*a, o); });
}

void register_inbetween(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<InbetweenArgs>();
  CLI::App* c = app.add_subcommand("inbetween", "Fill frames START..END-1 of a motion (their values are ignored); all others are kept");
  c->add_option("--in", a->in, "Motion (canonical, CMU or Bandai BVH, or another skeleton with --map)")->required();
  add_map_option(c, a->map);
  add_input_frame_options(c, a->frame);
  c->add_option("--gap", a->gap, "START:END, the unknown frames (30 fps frame indices)")->required();
  c->add_option("--out", a->out, "BVH with the gap filled, on the input's own rig (its joints, channels and frame rate)")->required();
  c->add_option("--joints", a->joints, "Also write joint positions (T,22,3) as .npy");
  c->add_option("--npz", a->npz, "Also write the motion as an AMASS-style .npz (root_orient, pose_body, trans; a folder in batch runs)");
  add_mesh_options(c, a->mesh);
  c->add_option("--method", a->method, "nrmf (priors), slerp (SLERP/LERP baseline) or hold (zero velocity)")
      ->check(CLI::IsMember({"nrmf", "slerp", "hold"}))
      ->capture_default_str();
  c->add_option("--priors", a->priors, tto::priors_help())->check(kPriorsList)->capture_default_str();
  c->add_option("--library", a->library,
                "Motion matching on your own motions instead of the model's library: a folder or glob of motions (.bvh, .npz) whose "
                "nearest windows pull the fill (needs library in --priors)");
  c->add_option("--library-k", a->library_k, "Motion matching: how many nearest windows are averaged")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  c->add_option("--report", a->report, kReportHelp);
  c->add_option("--truth", a->truth, kTruthHelp);
  c->add_flag("--force", a->force, "Batch runs: redo inputs whose output exists");
  add_common_options(c, o);
  c->callback([a, &o] {
    if (!is_batch_input(a->in)) return run_inbetween(*a, o);
    // One library for every input, so its windows are searched from the first input on.
    if (!a->library.empty())
      a->loaded = load_library(a->library);
    else if (a->method == "nrmf" && tto::parse_priors(a->priors).has("library"))
      a->loaded = load_model_option(o).motion_library;
    if (!a->joints.empty()) std::filesystem::create_directories(a->joints);
    if (!a->npz.empty()) std::filesystem::create_directories(a->npz);
    run_batch("inbetween", a->in, a->out, {".bvh", ".npz"}, ".bvh", a->force, o,
              [a](const std::string& in, const std::string& out, const CommonOptions& each) {
                InbetweenArgs b = *a;
                b.in = in, b.out = out;
                if (!a->joints.empty()) b.joints = a->joints + "/" + stem_of(in) + ".npy";
                if (!a->npz.empty()) b.npz = a->npz + "/" + stem_of(in) + ".npz";
                if (!a->mesh.mesh.empty()) b.mesh.mesh = a->mesh.mesh + "/" + stem_of(in) + ".obj";
                if (!a->report.empty()) b.report = a->report + "/" + stem_of(in);
                run_inbetween(b, each);
              });
  });
}

void register_denoise(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<DenoiseArgs>();
  CLI::App* c = app.add_subcommand("denoise", "Noisy 3-D joints (T,22,3) -> clean joints by test-time optimisation with the motion prior");
  c->add_option(
       "--in", a->in,
       "Noisy joints .npy (T,22,3), metres, 30 fps, SMPL-22 order, or a BVH of a skeleton nrmf reads (CMU, Bandai, canonical, or --map); "
       "or a folder/glob (then --out is a folder: X.npy for joints, X.bvh on its own rig for a BVH)")
      ->required();
  c->add_option("--out", a->out, "Clean joints .npy (T,22,3), or OUT.bvh: the motion on the input BVH's own rig (else canonical)")
      ->required();
  add_map_option(c, a->map);
  add_input_frame_options(c, a->frame);
  c->add_option("--bvh", a->bvh, "Also write the fitted motion as a canonical BVH (a folder in batch runs)");
  c->add_option("--npz", a->npz,
                "Also write the fitted motion as an AMASS-style .npz (root_orient, pose_body, trans; a folder in batch runs)");
  add_mesh_options(c, a->mesh);
  c->add_option("--report", a->report, kReportHelp);
  c->add_option("--truth", a->truth, kTruthHelp);
  c->add_option("--priors", a->priors, tto::priors_help())->check(kPriorsList)->capture_default_str();
  c->add_option("--scene", a->scene,
                "A scene (PROX format: SCENE.json with min, max, dim beside SCENE_sdf.npy): the body stays out of it, feet that start near "
                "a surface stay on it");
  c->add_option("--visibility", a->visibility, "Partial observations: (T,22) .npy weights in [0,1], 0 = hidden (those joints may be NaN)");
  c->add_option("--fps", a->fps,
                "Frame rate of a joints .npy (default 30): taken to 30 fps for the fit, the joints written back at this rate (BVH and "
                "npz outputs at 30 fps)")
      ->check(CLI::Range(1.0, 1000.0));
  c->add_flag("--keep-scale", a->keep_scale,
              "Optimise at the body's own size (default: the clip scaled to the training subjects' size and back, as the windowed "
              "priors know bodies of their size)");
  c->add_flag("--force", a->force, "Batch runs: redo inputs whose output exists");
  add_common_options(c, o);
  c->callback([a, &o] {
    if (!is_batch_input(a->in)) return run_denoise(*a, o);
    if (!a->visibility.empty()) throw Error("--visibility takes one clip, not a folder or glob");
    if (!a->bvh.empty()) std::filesystem::create_directories(a->bvh);
    if (!a->npz.empty()) std::filesystem::create_directories(a->npz);
    // Joints come back as joints, a BVH on its own rig.
    run_batch("denoise", a->in, a->out, {".npy", ".bvh"}, "", a->force, o,
              [a](const std::string& in, const std::string& out, const CommonOptions& each) {
                DenoiseArgs b = *a;
                b.in = in, b.out = out;
                if (lower_extension(in) != ".bvh") b.map.clear();  // the map is the folder's BVHs'
                if (!a->bvh.empty()) b.bvh = a->bvh + "/" + stem_of(in) + ".bvh";
                if (!a->npz.empty()) b.npz = a->npz + "/" + stem_of(in) + ".npz";
                if (!a->mesh.mesh.empty()) b.mesh.mesh = a->mesh.mesh + "/" + stem_of(in) + ".obj";
                if (!a->report.empty()) b.report = a->report + "/" + stem_of(in);
                run_denoise(b, each);
              });
  });
}

}  // namespace nrmf::cli
