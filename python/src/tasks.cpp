// The test-time optimisation tasks in Python: nrmf.denoise, inbetween, fit2d and
// generate with the CLI's options as keyword arguments and its checks, set-up and metrics, so a
// task through Python gives what the same command gives.
#include <pybind11/stl.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "host/import/import.hpp"
#include "host/io/camera.hpp"
#include "host/io/scene_sdf.hpp"
#include "host/motion/input_frame.hpp"
#include "host/motion/motion_formats.hpp"
#include "host/tto/task_report.hpp"
#include "host/tto/denoise.hpp"
#include "host/tto/fit2d.hpp"
#include "host/tto/generate.hpp"
#include "host/tto/inbetween.hpp"
#include "kernels/error.hpp"
#include "kernels/parallel/thread_budget.hpp"
#include "python/src/arrays.hpp"
#include "python/src/bindings.hpp"
#include "python/src/model_handle.hpp"
#include "python/src/motion_convert.hpp"

namespace nrmf::python {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// What every task returns: the joints, the motion and the metrics (the CLI's --metrics-out keys).
pyb::dict task_dict(const Motion& motion, const std::vector<Eigen::Vector3d>& joints, nlohmann::json metrics) {
  pyb::dict d;
  d["joints"] = vec3_out(joints, {motion.frames, kCanonicalJoints, 3});
  d["motion"] = motion;
  d["metrics"] = json_to_python(metrics);
  return d;
}

nlohmann::json stage_metrics(const tto::TaskResult& r) {
  nlohmann::json m = {{"stages", tto::stages_json(r.stages)}, {"energy_initial", r.energy_initial}, {"energy_final", r.energy_final}};
  m.update(tto::stages_summary(r.stages));
  return m;
}

// What the CLI's --units / --up and --truth do with a joints array: converted to metres and Y up
// and checked to be a human body (the CLI's words, `name` for the file).
struct InputWords {
  std::string units, up;
};

std::vector<Eigen::Vector3d> checked_joints(std::vector<Eigen::Vector3d> joints, const std::string& name, const InputWords& w) {
  to_metres_y_up(joints, int(joints.size() / kCanonicalJoints), name, w.units, w.up);
  return joints;
}

// truth: None, a joints array (T, 22, 3) or a Motion.
std::vector<Eigen::Vector3d> truth_of(pyb::handle truth, int frames, const InputWords& w) {
  if (truth.is_none()) return {};
  if (pyb::isinstance<Motion>(truth)) {
    const Motion& m = truth.cast<const Motion&>();
    if (m.frames != frames) throw Error("truth: " + std::to_string(m.frames) + " frames against the input's " + std::to_string(frames));
    return m.joint_positions();
  }
  return checked_joints(joints_from_array(to_npy(array_in(truth, "truth")), frames, "truth"), "truth", w);
}

// The report folder (report: its path, "" for none) and the truth's scores into the metrics, as
// the CLI's finish_task.
void finish(const std::string& report_dir, const tto::TaskReport& r, const Model& model, nlohmann::json& metrics) {
  const nlohmann::json truth = tto::report_or_score(report_dir, r, model);
  if (!truth.is_null()) metrics["truth"] = truth;
}

// joints: a (T, 22, 3) array, or a Motion whose bones are held (`nrmf denoise --in rig.bvh`).
pyb::dict denoise(ModelHandle& h, pyb::handle joints, const std::string& priors, pyb::handle visibility, const std::string& scene_path,
                  const std::string& units, const std::string& up, pyb::handle truth, const std::string& report_dir,
                  const std::string& command, bool keep_scale) {
  tto::DenoiseOptions opt;
  opt.priors.use = tto::parse_priors(priors);
  opt.normalise_body_scale = !keep_scale;
  const InputWords words{units, up};
  std::vector<Eigen::Vector3d> y;
  if (pyb::isinstance<Motion>(joints)) {
    if (!visibility.is_none()) throw pyb::value_error("visibility goes with a joints array, not a Motion");
    const Motion& m = joints.cast<const Motion&>();
    m.validate("joints");
    y = m.joint_positions();
    opt.bones = m.skeleton.bone_lengths();
    opt.rest_offsets = m.skeleton.offsets;
    opt.fit_rest = false;
    opt.lr_bone = 0;
  } else {
    const npy::Array in = to_npy(array_in(joints, "joints"));
    if (visibility.is_none()) {
      y = joints_from_array(in, -1, "joints");
    } else {
      npy::require_shape(in, {-1, kCanonicalJoints, 3}, "joints");
      std::tie(y, opt.visibility) = partial_joints_from_arrays(in, "joints", to_npy(array_in(visibility, "visibility")), "visibility");
    }
    y = checked_joints(std::move(y), "joints", words);
  }
  const int T = int(y.size() / kCanonicalJoints);
  if (T < 3) throw Error("joints: denoising needs at least 3 frames, found " + std::to_string(T));
  const std::vector<Eigen::Vector3d> gt = truth_of(truth, T, words);
  SceneSdf scene;
  if (!scene_path.empty()) scene = read_scene(scene_path), opt.scene.scene = &scene;
  tto::TaskResult r;
  h.run([&] { r = tto::denoise(h.model(), h.fields(), y, T, opt); });
  nlohmann::json metrics = stage_metrics(r);
  metrics.update({{"command", "denoise"},
                  {"frames", T},
                  {"scene", scene_path},
                  {"priors", opt.priors.use.to_string()},
                  {"timings_s", {{"init", r.seconds_init}, {"stage1", r.seconds_stage1}, {"stage2", r.seconds_stage2}}}});
  std::vector<Eigen::Vector3d> shown = y;  // hidden joints are drawn where the fit put them
  for (size_t i = 0; i < shown.size(); ++i)
    if (!opt.visibility.empty() && opt.visibility[i] <= 0) shown[i] = r.joints[i];
  tto::TaskReport rep{"denoise", command, {{"input", "#e15759", shown}, {"denoised", "#4e79a7", r.joints}}, r.motion, metrics, gt};
  rep.scene = opt.scene.scene;
  finish(report_dir, rep, h.model(), metrics);
  return task_dict(r.motion, r.joints, metrics);
}

// nrmf.MotionLibrary: joint arrays (T, 22, 3), as `--library` reads its files' joints.
std::shared_ptr<MotionLibrary> motion_library(const pyb::list& clips) {
  MotionClips c;
  for (size_t i = 0; i < clips.size(); ++i)
    c.push_back(joints_from_array(to_npy(array_in(clips[i], "clips[" + std::to_string(i) + "]")), -1, "clips[" + std::to_string(i) + "]"));
  return std::make_shared<MotionLibrary>(c);
}

// library: a MotionLibrary to search instead of the model's (None or empty: the model's).
pyb::dict inbetween(ModelHandle& h, const Motion& m, std::pair<int, int> gap, const std::string& method, const std::string& priors,
                    const std::shared_ptr<MotionLibrary>& library, int library_k, pyb::handle truth, const std::string& report_dir,
                    const std::string& command) {
  const auto [start, end] = gap;
  m.validate("motion");
  tto::check_gap(m, start, end);
  if (method != "nrmf" && method != "slerp" && method != "hold")
    throw pyb::value_error("method must be nrmf, slerp or hold, found '" + method + "'");
  const bool given = library && !library->empty();
  if (given && method != "nrmf") throw pyb::value_error("library needs method nrmf");
  if (library_k < 1) throw pyb::value_error("library_k must be at least 1");
  tto::InbetweenOptions opt;
  opt.priors.use = tto::parse_priors(priors);
  if (given && !opt.priors.use.has("library")) throw pyb::value_error("library needs \"library\" in priors");
  opt.priors.library = given ? library.get() : nullptr;
  opt.priors.library_k = library_k;
  const std::vector<Eigen::Vector3d> gt = truth_of(truth, m.frames, {});
  const auto t0 = std::chrono::steady_clock::now();
  Motion out;
  std::vector<tto::StageReport> stages;
  h.run([&] {
    if (method == "slerp") {
      out = tto::slerp_inbetween(m, start, end);
    } else if (method == "hold") {
      out = tto::hold_inbetween(m, start, end);
    } else {
      tto::TaskResult r = tto::nrmf_inbetween(h.model(), h.fields(), m, start, end, opt);
      out = std::move(r.motion);
      stages = r.stages;
    }
  });
  nlohmann::json metrics = {{"command", "inbetween"},
                            {"frames", m.frames},
                            {"priors", opt.priors.use.to_string()},
                            {"gap", {start, end}},
                            {"method", method},
                            {"stages", tto::stages_json(stages)},
                            {"timings_s", {{"inbetween", seconds_since(t0)}}}};
  metrics.update(tto::stages_summary(stages));
  tto::TaskReport rep{"inbetween",
                      command,
                      {{"input (gap frames as given)", "#e15759", m.joint_positions()}, {"filled", "#4e79a7", out.joint_positions()}},
                      out,
                      metrics,
                      gt,
                      {{start, end}}};
  finish(report_dir, rep, h.model(), metrics);
  return task_dict(out, out.joint_positions(), metrics);
}

// camera: a CAM.json path or its JSON text (the package turns a dict into that text).
Camera camera_of(const std::string& camera) {
  const size_t first = camera.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && camera[first] == '{') return parse_camera(camera, "camera");
  return read_camera(camera);
}

pyb::dict fit2d(ModelHandle& h, pyb::handle keypoints, const std::string& camera, pyb::handle init, double height, pyb::handle bones,
                const std::string& priors, const std::string& scene_path, const std::string& units, const std::string& up,
                pyb::handle truth, const std::string& report_dir, const std::string& command, const std::string& keypoint_format) {
  const Camera cam = camera_of(camera);
  const npy::Array kp = to_npy(array_in(keypoints, "keypoints"));
  const std::vector<double> kp_clean = tto::checked_keypoints(kp, "keypoints", parse_keypoint_format(keypoint_format));
  const int T = int(kp.shape[0]);
  if (height != 0 && !(height >= 0.3 && height <= 3.0)) throw pyb::value_error("height must lie in [0.3, 3] metres");
  tto::Fit2dOptions opt;
  opt.priors.use = tto::parse_priors(priors);
  // The body's scale: a height, or the bones of another body (a Motion, or a BVH / model path).
  Skeleton other;
  std::string other_source = "bones";
  if (!bones.is_none()) {
    if (height > 0) throw pyb::value_error("give height or bones, not both");
    if (pyb::isinstance<Motion>(bones)) {
      other = bones.cast<const Motion&>().skeleton;
    } else {
      other_source = bones.cast<std::string>();
      other = std::filesystem::path(other_source).extension() == ".h5" ? load_model(other_source).skeleton
                                                                       : import_file(other_source).motion.skeleton;
    }
  }
  const std::vector<Eigen::Vector3d> start =
      tto::fit2d_start(h.model().skeleton, height, bones.is_none() ? nullptr : &other, other_source, cam, kp_clean, T,
                       init.is_none() ? std::vector<Eigen::Vector3d>{}
                                      : checked_joints(joints_from_array(to_npy(array_in(init, "init")), T, "init"), "init", {units, up}),
                       opt);
  const std::vector<Eigen::Vector3d> gt = truth_of(truth, T, {units, up});
  SceneSdf scene;
  if (!scene_path.empty()) scene = read_scene(scene_path), opt.scene.scene = &scene;
  tto::TaskResult r;
  h.run([&] { r = tto::fit2d(h.model(), h.fields(), cam, kp_clean, start, T, opt); });
  nlohmann::json metrics = stage_metrics(r);
  metrics.update({{"command", "fit2d"},
                  {"frames", T},
                  {"priors", opt.priors.use.to_string()},
                  {"scene", scene_path},
                  {"timings_s", {{"init", r.seconds_init}, {"optimise", r.seconds_stage1}}}});
  tto::TaskReport rep{"fit2d", command, {{"initial estimate", "#e15759", start}, {"fitted", "#4e79a7", r.joints}}, r.motion, metrics, gt};
  rep.camera = &cam;
  rep.keypoints = kp_clean;
  rep.scene = opt.scene.scene;
  finish(report_dir, rep, h.model(), metrics);
  pyb::dict d = task_dict(r.motion, r.joints, metrics);
  d["start"] = vec3_out(start, {T, kCanonicalJoints, 3});
  return d;
}

pyb::dict generate(ModelHandle& h, int frames, int count, uint64_t seed, pyb::handle start, const std::string& sampler_name) {
  if (frames < 2 || count < 1) throw pyb::value_error("frames must be at least 2 and count at least 1");
  const tto::Sampler sampler = tto::parse_sampler(sampler_name);
  const Motion* from = nullptr;
  if (!start.is_none()) {
    from = &start.cast<const Motion&>();
    if (from->frames < 2) throw Error("start: a start motion needs at least 2 frames");
  }
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Motion> motions =
      h.run([&] { return tto::generate_motions(h.model(), h.fields(), frames, count, seed, from, {}, sampler); });
  auto joints = array_out<double>({count, frames, kCanonicalJoints, 3});
  double* p = joints.mutable_data();
  for (const Motion& m : motions)
    for (const auto& x : m.joint_positions()) *p++ = x.x(), *p++ = x.y(), *p++ = x.z();
  pyb::dict d;
  d["joints"] = joints;
  d["motions"] = motions;
  d["metrics"] =
      json_to_python({{"command", "generate"}, {"count", count}, {"frames", frames}, {"timings_s", {{"total", seconds_since(t0)}}}});
  return d;
}

}  // namespace

void bind_tasks(pyb::module_& m) {
  using namespace pybind11::literals;
  // The CLI's defaults: every prior, the library only where there is a gap to fill.
  const std::string all = tto::Priors().without("library").to_string(), with_library = tto::Priors().to_string();
  m.attr("TASK_PRIORS") = all;
  m.attr("INBETWEEN_PRIORS") = with_library;
  m.def("denoise", &denoise, "model"_a, "joints"_a, pyb::kw_only(), "priors"_a = all, "visibility"_a = pyb::none(), "scene"_a = "",
        "units"_a = "", "up"_a = "", "truth"_a = pyb::none(), "report"_a = "", "command"_a = "", "keep_scale"_a = false);
  m.def("inbetween", &inbetween, "model"_a, "motion"_a, "gap"_a, pyb::kw_only(), "method"_a = "nrmf", "priors"_a = with_library,
        "library"_a = nullptr, "library_k"_a = tto::PriorOptions().library_k, "truth"_a = pyb::none(), "report"_a = "", "command"_a = "");
  pyb::class_<MotionLibrary, std::shared_ptr<MotionLibrary>>(
      m, "MotionLibrary",
      "Joint-position clips that in-betweening's motion matching searches; each gap shape's search is built once and kept.")
      .def(pyb::init(&motion_library), "clips"_a)
      .def_property_readonly("clips", &MotionLibrary::clips)
      .def_property_readonly("frames", &MotionLibrary::total_frames);
  m.def("fit2d", &fit2d, "model"_a, "keypoints"_a, "camera"_a, pyb::kw_only(), "init"_a = pyb::none(), "height"_a = 0.0,
        "bones"_a = pyb::none(), "priors"_a = all, "scene"_a = "", "units"_a = "", "up"_a = "", "truth"_a = pyb::none(), "report"_a = "",
        "command"_a = "", "keypoint_format"_a = "auto");
  m.def("generate", &generate, "model"_a, pyb::kw_only(), "frames"_a = 120, "count"_a = 1, "seed"_a = 0, "start"_a = pyb::none(),
        "sampler"_a = "integrator");
}

}  // namespace nrmf::python
