// `nrmf train` (data -> model file) and `nrmf score` (per-frame field values), DESIGN §4, issue 3.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "host/cli/backend.hpp"
#include "host/cli/batch.hpp"
#include "host/cli/cli.hpp"
#include "host/cli/progress.hpp"
#include "host/cli/task_report.hpp"
#include "kernels/vulkan/field_evaluator.hpp"
#include "host/fields/scoring.hpp"
#include "host/fields/train_model.hpp"
#include "host/import/import.hpp"
#include "host/io/text_file.hpp"
#include "host/tto/denoise.hpp"
#include "host/tto/fit2d.hpp"
#include "host/tto/generate.hpp"
#include "host/tto/inbetween.hpp"
#include "kernels/projection/rmf_grad.hpp"
#include "kernels/error.hpp"

namespace nrmf::cli {

Model load_model_option(const CommonOptions& o) {
  const std::string path = o.model.empty() ? shipped_model_path() : o.model;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw Error("no model at '" + path + "' (train one with: nrmf train --out " + path + ")");
  return load_model(path);
}

namespace {

nlohmann::json stages_json(const std::vector<tto::StageReport>& stages) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& st : stages) {
    out.push_back({{"name", st.name},
                   {"iterations", st.iterations},
                   {"energy_start", st.energy_start},
                   {"energy_end", st.energy_end},
                   {"last_relative_change", st.last_relative_change},
                   {"converged", st.converged}});
  }
  return out;
}

bool all_converged(const std::vector<tto::StageReport>& stages) {
  return std::all_of(stages.begin(), stages.end(), [](const auto& s) { return s.converged; });
}

struct TrainArgs {
  std::vector<std::string> data;
  std::string out, cache, skeleton;
  long samples = 200000;
  int steps = 3000, batch = 2048, checkpoint_every = 250;
  double lr = 1e-3;
  bool resume = false;
};

void run_train(const TrainArgs& a, const CommonOptions& o, const std::string& cmdline) {
  apply_common_options(o);
  require_output_dir(a.out);
  if (a.samples < 1 || a.steps < 1 || a.batch < 2 || a.checkpoint_every < 1)
    throw Error("--samples, --steps, --batch and --checkpoint-every must be positive");
  TrainModelOptions t;
  t.data_dirs = a.data.empty() ? std::vector<std::string>{default_data_dir()} : a.data;
  t.out = a.out;
  t.cache = a.cache;
  t.samples = a.samples;
  t.train.steps = a.steps;
  t.train.batch_noisy = a.batch / 2;
  t.train.batch_clean = a.batch - a.batch / 2;
  t.train.lr_max = a.lr;
  t.train.resume = a.resume;
  t.train.checkpoint_every = a.checkpoint_every;
  t.amass_skeleton = a.skeleton;
  t.seed = o.seed;
  t.command = cmdline;
  std::array<FieldTrainReport, 3> rep;
  const Model m = train_model(t, &rep);
  nlohmann::json metrics = {{"command", "train"}, {"model", a.out}, {"provenance", m.provenance}};
  for (int k = 0; k < 3; ++k)
    metrics["fields"][field_name(FieldKind(k))] = {{"target_seconds", rep[k].target_seconds},
                                                   {"target_queries_per_second", rep[k].queries_per_second},
                                                   {"targets_from_cache", rep[k].cache_hit},
                                                   {"train_seconds", rep[k].stats.seconds},
                                                   {"resumed_from_step", rep[k].stats.resumed_from},
                                                   {"final_l1", rep[k].stats.l1},
                                                   {"final_clean", rep[k].stats.clean}};
  write_metrics(o, metrics);
  std::fprintf(stderr, "nrmf train: model written to %s (%.0f s)\n", a.out.c_str(), m.provenance["total_seconds"].get<double>());
}

struct ScoreArgs {
  std::string in, out;
  bool force = false;
};

void run_score(const ScoreArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_output_dir(a.out);
  const auto t0 = std::chrono::steady_clock::now();
  const Model model = load_model_option(o);
  const Imported im = import_file(a.in);
  const Backend backend = open_backend(o);
  const auto t1 = std::chrono::steady_clock::now();
  const FrameScores s = score_motion(model, im.motion, [&](const mlp::FieldNet& n) { return backend.make(n, 0); });
  const auto t2 = std::chrono::steady_clock::now();
  std::string csv = "frame,pose,velocity,acceleration\n";
  char line[128];
  for (int t = 0; t < im.motion.frames; ++t) {
    std::snprintf(line, sizeof line, "%d,%.7g,", t, double(s.pose[t]));
    csv += line;
    // The last frames have no forward-difference velocity / acceleration: left empty.
    if (t < int(s.velocity.size())) {
      std::snprintf(line, sizeof line, "%.7g", double(s.velocity[t]));
      csv += line;
    }
    csv += ",";
    if (t < int(s.acceleration.size())) {
      std::snprintf(line, sizeof line, "%.7g", double(s.acceleration[t]));
      csv += line;
    }
    csv += "\n";
  }
  io::write_file_atomic(a.out, csv);
  double mp = 0;
  for (float v : s.pose) mp += v;
  write_metrics(o, {{"command", "score"},
                    {"frames", im.motion.frames},
                    {"backend", backend.name()},
                    {"device", backend.device()},
                    {"mean_pose", im.motion.frames ? mp / im.motion.frames : 0.0},
                    {"timings_s", {{"load", std::chrono::duration<double>(t1 - t0).count()}, {"score", std::chrono::duration<double>(t2 - t1).count()}}}});
}

struct ProjectArgs {
  std::string in, out, rule = "group";
  bool force = false;
  ProjectionOptions opt;
};

void run_project(const ProjectArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_output_dir(a.out);
  const auto t0 = std::chrono::steady_clock::now();
  const Model model = load_model_option(o);
  Motion m = import_file(a.in).motion;
  ProjectionOptions opt = a.opt;
  opt.rule = a.rule == "nrdf" ? PoseStepRule::Nrdf : PoseStepRule::Group;
  const int J = kModelledJoints;
  std::vector<Quatd> theta(size_t(m.frames) * J);
  for (int t = 0; t < m.frames; ++t)
    for (int j = 0; j < J; ++j) theta[size_t(t) * J + j] = m.rotation(t, j + 1);
  const Backend backend = open_backend(o);
  const auto t1 = std::chrono::steady_clock::now();
  std::vector<ProjectionResult> res;
  if (backend.context()) {
    // The whole loop runs on the device; the pose features are the quaternions themselves.
    vk::VulkanFieldEvaluator dev(model.field(FieldKind::Pose), *backend.context(), 0);
    std::vector<float> x(theta.size() * 4);
    for (size_t i = 0; i < theta.size(); ++i) {
      const Quatd q = so3::canonical_hemisphere(theta[i]);
      x[4 * i] = float(q.w), x[4 * i + 1] = float(q.x), x[4 * i + 2] = float(q.y), x[4 * i + 3] = float(q.z);
    }
    res = dev.project(x.data(), m.frames, opt);
    for (size_t i = 0; i < theta.size(); ++i) theta[i] = Quatd{x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]}.normalized();
  } else {
    auto eval = mlp::make_fast_evaluator(model.field(FieldKind::Pose));
    res = project_poses(*eval, theta.data(), m.frames, opt);
  }
  const auto t2 = std::chrono::steady_clock::now();
  for (int t = 0; t < m.frames; ++t)
    for (int j = 0; j < J; ++j) m.rotation(t, j + 1) = theta[size_t(t) * J + j];
  bvh::write(to_bvh(m), a.out);
  double f0 = 0, f1 = 0, iters = 0;
  int converged = 0, max_it = 0;
  for (const auto& r : res) {
    f0 += r.f_initial, f1 += r.f_final, iters += r.iterations;
    converged += r.converged;
    max_it = std::max(max_it, r.iterations);
  }
  const double n = std::max(1, m.frames);
  std::fprintf(stderr, "nrmf project: %d frames, pose field %.4f -> %.4f (mean), %d/%d converged, %.1f iterations on average\n",
               m.frames, f0 / n, f1 / n, converged, m.frames, iters / n);
  write_metrics(o, {{"command", "project"},
                    {"frames", m.frames},
                    {"rule", a.rule},
                    {"backend", backend.name()},
                    {"device", backend.device()},
                    {"alpha", opt.alpha},
                    {"tolerance", opt.tolerance},
                    {"pose_f_mean_before", f0 / n},
                    {"pose_f_mean_after", f1 / n},
                    {"converged", converged},
                    {"iterations_mean", iters / n},
                    {"iterations_max", max_it},
                    {"timings_s", {{"load", std::chrono::duration<double>(t1 - t0).count()}, {"project", std::chrono::duration<double>(t2 - t1).count()}}}});
}

// The tasks' field evaluators on the chosen backend.
FieldFactory backend_fields(const Backend& b) {
  return [&b](const mlp::FieldNet& n, FieldKind k) { return b.make(n, int(k)); };
}

// The joints (T,22,3) as .npy and, when asked, the motion as a BVH; both are formatted before
// either is written.
void write_fit(const tto::DenoiseResult& r, const std::string& npy_path, const std::string& bvh_path) {
  const std::string npy_bytes = npy::format(positions_array(r.joints, r.motion.frames));
  const std::string bvh_bytes = bvh_path.empty() ? "" : bvh::format(to_bvh(r.motion));
  io::write_file_atomic(npy_path, npy_bytes);
  if (!bvh_path.empty()) io::write_file_atomic(bvh_path, bvh_bytes);
}

// Reads a (T,22,3) joints array, checking shape and finiteness (frames: -1 = any).
std::vector<Eigen::Vector3d> read_joints(const std::string& path, long frames) {
  const npy::Array in = npy::read(path);
  npy::require_shape(in, {frames, kCanonicalJoints, 3}, path);
  npy::require_finite(in, path);
  std::vector<Eigen::Vector3d> y(size_t(in.shape[0]) * kCanonicalJoints);
  for (size_t i = 0; i < y.size(); ++i) y[i] = Eigen::Vector3d(in.data[3 * i], in.data[3 * i + 1], in.data[3 * i + 2]);
  return y;
}

struct DenoiseArgs {
  std::string in, out, bvh, report, visibility;
  bool force = false;
};

// Partial observations: (T, 22) weights in [0, 1], 0 = hidden; the joints may hold NaN exactly
// where the weight is 0. Returns the joints (hidden ones as read) and the weights.
std::pair<std::vector<Eigen::Vector3d>, std::vector<double>> read_partial_joints(const std::string& joints_path, const std::string& vis_path) {
  const npy::Array in = npy::read(joints_path);
  npy::require_shape(in, {-1, kCanonicalJoints, 3}, joints_path);
  const npy::Array v = npy::read(vis_path);
  npy::require_shape(v, {in.shape[0], kCanonicalJoints}, vis_path);
  npy::require_finite(v, vis_path);
  std::vector<Eigen::Vector3d> y(size_t(in.shape[0]) * kCanonicalJoints);
  std::vector<double> w(v.data.begin(), v.data.end());
  for (size_t i = 0; i < y.size(); ++i) {
    if (w[i] < 0 || w[i] > 1) throw Error(vis_path + ": visibility must lie in [0, 1], found " + std::to_string(w[i]) + " at " + npy::index_string(v.shape, i));
    y[i] = Eigen::Vector3d(in.data[3 * i], in.data[3 * i + 1], in.data[3 * i + 2]);
    if (w[i] > 0 && !y[i].allFinite())
      throw Error(joints_path + ": non-finite value at " + npy::index_string({in.shape[0], kCanonicalJoints}, i) + " of a seen joint (hidden ones need visibility 0)");
  }
  return {y, w};
}

void run_denoise(const DenoiseArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_output_dir(a.out);
  if (!a.bvh.empty()) require_output_dir(a.bvh);
  const auto t0 = std::chrono::steady_clock::now();
  const Model model = load_model_option(o);
  std::vector<Eigen::Vector3d> y;
  tto::DenoiseOptions opt;
  if (a.visibility.empty())
    y = read_joints(a.in, -1);
  else
    std::tie(y, opt.visibility) = read_partial_joints(a.in, a.visibility);
  const int T = int(y.size() / kCanonicalJoints);
  if (T < 3) throw Error(a.in + ": denoising needs at least 3 frames, found " + std::to_string(T));
  const auto t1 = std::chrono::steady_clock::now();
  const Backend backend = open_backend(o);
  opt.fields = backend_fields(backend);
  Progress progress("nrmf denoise", opt.stage1_iterations + opt.stage2_iterations, "iterations");
  opt.progress = [&](int done, int) { progress.update(done); };
  const tto::DenoiseResult r = tto::denoise(model, y, T, opt);
  progress.finish();
  write_fit(r, a.out, a.bvh);
  if (!a.report.empty()) {
    std::vector<Eigen::Vector3d> shown = y;  // hidden joints are drawn where the fit put them
    for (size_t i = 0; i < shown.size(); ++i)
      if (!opt.visibility.empty() && opt.visibility[i] <= 0) shown[i] = r.joints[i];
    write_task_report(a.report, "denoise", {{"input", "#e15759", shown}, {"denoised", "#4e79a7", r.joints}}, model, r.motion);
  }
  std::fprintf(stderr, "nrmf denoise: %d frames in %.2f s (init %.2f, stage I %.2f, stage II %.2f)\n", T, r.seconds_init + r.seconds_stage1 + r.seconds_stage2,
               r.seconds_init, r.seconds_stage1, r.seconds_stage2);
  write_metrics(o, {{"command", "denoise"},
                    {"frames", T},
                    {"energy_initial", r.energy_initial},
                    {"energy_final", r.energy_final},
                    {"stages", stages_json(r.stages)},
                    {"converged", all_converged(r.stages)},
                    {"timings_s",
                     {{"load", std::chrono::duration<double>(t1 - t0).count()},
                      {"init", r.seconds_init},
                      {"stage1", r.seconds_stage1},
                      {"stage2", r.seconds_stage2}}}});
}

struct InbetweenArgs {
  std::string in, gap, out, joints, report, method = "nrmf";
  bool force = false;
};

void run_inbetween(const InbetweenArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_output_dir(a.out);
  if (!a.joints.empty()) require_output_dir(a.joints);
  int start = 0, end = 0;
  char extra = 0;
  if (std::sscanf(a.gap.c_str(), "%d:%d%c", &start, &end, &extra) != 2) throw Error("--gap must be START:END, found '" + a.gap + "'");
  const auto t0 = std::chrono::steady_clock::now();
  const Motion m = import_file(a.in).motion;
  // Input errors first: opening the backend may print a notice, and an error must stand alone.
  tto::check_gap(m, start, end);
  // The baselines need no model, unless the report scores their result.
  const Model model = a.method == "nrmf" || !a.report.empty() ? load_model_option(o) : Model{};
  const auto t1 = std::chrono::steady_clock::now();
  const Backend backend = open_backend(o);
  tto::InbetweenOptions opt;
  opt.fields = backend_fields(backend);
  Progress progress("nrmf inbetween", opt.iterations, "iterations");
  opt.progress = [&](int done, int) { progress.update(done); };
  std::vector<tto::StageReport> stages(a.method == "nrmf" ? 1 : 0);
  const Motion out = a.method == "slerp" ? tto::slerp_inbetween(m, start, end)
                     : a.method == "hold" ? tto::hold_inbetween(m, start, end)
                                          : tto::nrmf_inbetween(model, m, start, end, opt, &stages[0]);
  progress.finish();
  const auto t2 = std::chrono::steady_clock::now();
  const std::string bvh_bytes = bvh::format(to_bvh(out));
  const std::string npy_bytes = a.joints.empty() ? "" : npy::format(positions_array(out));
  io::write_file_atomic(a.out, bvh_bytes);
  if (!a.joints.empty()) io::write_file_atomic(a.joints, npy_bytes);
  if (!a.report.empty())
    write_task_report(a.report, "inbetween", {{"input (gap frames as given)", "#e15759", m.joint_positions()}, {"filled", "#4e79a7", out.joint_positions()}},
                      model, out);
  std::fprintf(stderr, "nrmf inbetween: frames %d..%d of %d filled by %s in %.2f s\n", start, end - 1, m.frames, a.method.c_str(),
               std::chrono::duration<double>(t2 - t1).count());
  write_metrics(o, {{"command", "inbetween"},
                    {"frames", m.frames},
                    {"gap", {start, end}},
                    {"method", a.method},
                    {"stages", stages_json(stages)},
                    {"converged", all_converged(stages)},
                    {"timings_s", {{"load", std::chrono::duration<double>(t1 - t0).count()}, {"inbetween", std::chrono::duration<double>(t2 - t1).count()}}}});
}

struct GenerateArgs {
  int frames = 120, count = 1;
  std::string out, bvh_prefix;
};

void run_generate(const GenerateArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_output_dir(a.out);
  if (!a.bvh_prefix.empty()) require_output_dir(a.bvh_prefix + "0.bvh");
  if (a.frames < 2 || a.count < 1) throw Error("--frames must be at least 2 and --count at least 1");
  const auto t0 = std::chrono::steady_clock::now();
  const Model model = load_model_option(o);
  const Backend backend = open_backend(o);
  tto::GenerateOptions opt;
  opt.integrator.fields = backend_fields(backend);
  std::vector<Motion> motions(size_t(a.count));
  Progress progress("nrmf generate", a.count, "motions");
  for (int k = 0; k < a.count; ++k) {
    motions[size_t(k)] = tto::generate_motion(model, a.frames, o.seed * 1000003 + uint64_t(k), opt);
    progress.update(k + 1);
  }
  progress.finish();
  npy::Array out;
  out.shape = {a.count, a.frames, kCanonicalJoints, 3};
  for (const Motion& m : motions)
    for (const auto& p : m.joint_positions()) out.data.insert(out.data.end(), {p.x(), p.y(), p.z()});
  io::write_file_atomic(a.out, npy::format(out));
  if (!a.bvh_prefix.empty())
    for (int k = 0; k < a.count; ++k) bvh::write(to_bvh(motions[size_t(k)]), a.bvh_prefix + std::to_string(k) + ".bvh");
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "nrmf generate: %d motions of %d frames in %.2f s\n", a.count, a.frames, sec);
  write_metrics(o, {{"command", "generate"}, {"count", a.count}, {"frames", a.frames}, {"timings_s", {{"total", sec}}}});
}

struct Fit2dArgs {
  std::string keypoints, camera, init, out, bvh, report;
  bool force = false;
};

void run_fit2d(const Fit2dArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_output_dir(a.out);
  if (!a.bvh.empty()) require_output_dir(a.bvh);
  const auto t0 = std::chrono::steady_clock::now();
  const Model model = load_model_option(o);
  const Camera cam = read_camera(a.camera);
  const npy::Array kp = npy::read(a.keypoints);
  npy::require_shape(kp, {-1, kCanonicalJoints, 3}, a.keypoints);
  npy::Array kp_clean = kp;
  // A missing keypoint (confidence 0) may carry NaN coordinates, as detectors often write them.
  for (size_t i = 0; i + 2 < kp_clean.data.size(); i += 3)
    if (kp_clean.data[i + 2] == 0) kp_clean.data[i] = kp_clean.data[i + 1] = 0;
  npy::require_finite(kp_clean, a.keypoints);
  for (size_t i = 2; i < kp_clean.data.size(); i += 3)
    if (kp_clean.data[i] < 0) throw Error(a.keypoints + ": confidence at " + npy::index_string(kp.shape, i) + " is negative");
  const int T = int(kp.shape[0]);
  if (T < 3) throw Error(a.keypoints + ": fitting needs at least 3 frames, found " + std::to_string(T));
  tto::Fit2dOptions opt;
  std::vector<Eigen::Vector3d> init;
  if (a.init.empty()) {
    init = tto::joints_from_keypoints(model.skeleton, cam, kp_clean.data, T);
    opt.init_mask = tto::pelvis_only_mask(T);
    opt.fit_bones = false;
  } else {
    init = read_joints(a.init, kp.shape[0]);
  }
  const auto t1 = std::chrono::steady_clock::now();
  const Backend backend = open_backend(o);
  opt.fields = backend_fields(backend);
  Progress progress("nrmf fit2d", opt.iterations, "iterations");
  opt.progress = [&](int done, int) { progress.update(done); };
  const tto::DenoiseResult r = tto::fit2d(model, cam, kp_clean.data, init, T, opt);
  progress.finish();
  write_fit(r, a.out, a.bvh);
  if (!a.report.empty()) write_task_report(a.report, "fit2d", {{"initial estimate", "#e15759", init}, {"fitted", "#4e79a7", r.joints}}, model, r.motion);
  std::fprintf(stderr, "nrmf fit2d: %d frames in %.2f s\n", T, r.seconds_init + r.seconds_stage1);
  write_metrics(o, {{"command", "fit2d"},
                    {"frames", T},
                    {"stages", stages_json(r.stages)},
                    {"converged", all_converged(r.stages)},
                    {"energy_initial", r.energy_initial},
                    {"energy_final", r.energy_final},
                    {"timings_s", {{"load", std::chrono::duration<double>(t1 - t0).count()}, {"init", r.seconds_init}, {"optimise", r.seconds_stage1}}}});
}

}  // namespace

void register_fit2d(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<Fit2dArgs>();
  CLI::App* c = app.add_subcommand("fit2d", "2-D keypoints (T,22,3: u, v, confidence) + camera -> 3-D joints (T,22,3)");
  c->add_option("--keypoints", a->keypoints, "Keypoints .npy (T,22,3); confidence 0 = missing")->required();
  c->add_option("--camera", a->camera, "CAM.json: fx, fy, cx, cy, width, height, R (3x3), t (3); x_c = R X + t")->required();
  c->add_option("--init", a->init, "Per-frame 3-D estimate .npy (T,22,3) to start from (else a start from the keypoints alone)");
  c->add_option("--out", a->out, "Fitted joints .npy (T,22,3)")->required();
  c->add_option("--bvh", a->bvh, "Also write the fitted motion as a canonical BVH (a folder in batch runs)");
  c->add_option("--report", a->report, "Also write a report folder: view.html (initial estimate vs fit), change.svg, fields.svg");
  c->add_flag("--force", a->force, "Batch runs: redo inputs whose output exists");
  add_common_options(c, o);
  c->callback([a, &o] {
    if (!is_batch_input(a->keypoints)) return run_fit2d(*a, o);
    if (!a->bvh.empty()) std::filesystem::create_directories(a->bvh);
    // Per keypoint file X.npy: --init and --camera may be folders holding X.npy and X.json.
    run_batch("fit2d", a->keypoints, a->out, {".npy"}, ".npy", a->force, o, [a](const std::string& in, const std::string& out, const CommonOptions& each) {
      Fit2dArgs b = *a;
      const std::string s = stem_of(in);
      b.keypoints = in, b.out = out;
      if (std::filesystem::is_directory(a->init)) b.init = a->init + "/" + s + ".npy";
      if (std::filesystem::is_directory(a->camera)) b.camera = a->camera + "/" + s + ".json";
      if (!a->bvh.empty()) b.bvh = a->bvh + "/" + s + ".bvh";
      if (!a->report.empty()) b.report = a->report + "/" + s;
      run_fit2d(b, each);
    });
  });
}

void register_generate(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<GenerateArgs>();
  CLI::App* c = app.add_subcommand("generate", "Roll out K motions of N frames from random plausible states (RMF-Integrator)");
  c->add_option("--frames", a->frames, "Frames per motion (30 fps)")->capture_default_str();
  c->add_option("--count", a->count, "Number of motions")->capture_default_str();
  c->add_option("--out", a->out, "Joint positions (K,N,22,3) .npy")->required();
  c->add_option("--bvh-prefix", a->bvh_prefix, "Also write PREFIX0.bvh, PREFIX1.bvh, ...");
  add_common_options(c, o);
  c->callback([a, &o] { run_generate(*a, o); });
}

void register_inbetween(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<InbetweenArgs>();
  CLI::App* c = app.add_subcommand("inbetween", "Fill frames START..END-1 of a motion (their values are ignored); all others are kept");
  c->add_option("--in", a->in, "Motion (canonical, CMU or Bandai BVH)")->required();
  c->add_option("--gap", a->gap, "START:END, the unknown frames (30 fps frame indices)")->required();
  c->add_option("--out", a->out, "Canonical BVH with the gap filled")->required();
  c->add_option("--joints", a->joints, "Also write joint positions (T,22,3) as .npy");
  c->add_option("--method", a->method, "nrmf (priors), slerp (SLERP/LERP baseline) or hold (zero velocity)")
      ->check(CLI::IsMember({"nrmf", "slerp", "hold"}))
      ->capture_default_str();
  c->add_option("--report", a->report, "Also write a report folder: view.html (input vs filled), change.svg, fields.svg");
  c->add_flag("--force", a->force, "Batch runs: redo inputs whose output exists");
  add_common_options(c, o);
  c->callback([a, &o] {
    if (!is_batch_input(a->in)) return run_inbetween(*a, o);
    if (!a->joints.empty()) std::filesystem::create_directories(a->joints);
    run_batch("inbetween", a->in, a->out, {".bvh", ".npz"}, ".bvh", a->force, o, [a](const std::string& in, const std::string& out, const CommonOptions& each) {
      InbetweenArgs b = *a;
      b.in = in, b.out = out;
      if (!a->joints.empty()) b.joints = a->joints + "/" + stem_of(in) + ".npy";
      if (!a->report.empty()) b.report = a->report + "/" + stem_of(in);
      run_inbetween(b, each);
    });
  });
}

void register_denoise(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<DenoiseArgs>();
  CLI::App* c = app.add_subcommand("denoise", "Noisy 3-D joints (T,22,3) -> clean joints by test-time optimisation with the motion prior");
  c->add_option("--in", a->in, "Noisy joints .npy (T,22,3), metres, 30 fps, SMPL-22 order; or a folder/glob (then --out is a folder)")->required();
  c->add_option("--out", a->out, "Clean joints .npy (T,22,3)")->required();
  c->add_option("--bvh", a->bvh, "Also write the fitted motion as a canonical BVH (a folder in batch runs)");
  c->add_option("--report", a->report, "Also write a report folder: view.html (input vs result), change.svg, fields.svg");
  c->add_option("--visibility", a->visibility, "Partial observations: (T,22) .npy weights in [0,1], 0 = hidden (those joints may be NaN)");
  c->add_flag("--force", a->force, "Batch runs: redo inputs whose output exists");
  add_common_options(c, o);
  c->callback([a, &o] {
    if (!is_batch_input(a->in)) return run_denoise(*a, o);
    if (!a->visibility.empty()) throw Error("--visibility takes one clip, not a folder or glob");
    if (!a->bvh.empty()) std::filesystem::create_directories(a->bvh);
    run_batch("denoise", a->in, a->out, {".npy"}, ".npy", a->force, o, [a](const std::string& in, const std::string& out, const CommonOptions& each) {
      DenoiseArgs b = *a;
      b.in = in, b.out = out;
      if (!a->bvh.empty()) b.bvh = a->bvh + "/" + stem_of(in) + ".bvh";
      if (!a->report.empty()) b.report = a->report + "/" + stem_of(in);
      run_denoise(b, each);
    });
  });
}

void register_project(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<ProjectArgs>();
  CLI::App* c = app.add_subcommand("project", "Project every frame's pose onto the pose field's zero-level set (RMF-Grad)");
  c->add_option("--in", a->in, "Motion (canonical, CMU or Bandai BVH)")->required();
  c->add_option("--out", a->out, "Projected canonical BVH")->required();
  c->add_option("--rule", a->rule, "Pose step: group (exp map along the body-frame gradient) or nrdf")
      ->check(CLI::IsMember({"group", "nrdf"}))
      ->capture_default_str();
  c->add_option("--alpha", a->opt.alpha, "Step size factor (step = alpha * f per joint)")->capture_default_str();
  c->add_option("--iterations", a->opt.max_iterations, "Maximum iterations")->capture_default_str();
  c->add_option("--tolerance", a->opt.tolerance, "Converged when f <= tolerance")->capture_default_str();
  c->add_flag("--force", a->force, "Batch runs: redo inputs whose output exists");
  add_common_options(c, o);
  c->callback([a, &o] {
    if (!is_batch_input(a->in)) return run_project(*a, o);
    run_batch("project", a->in, a->out, {".bvh", ".npz"}, ".bvh", a->force, o, [a](const std::string& in, const std::string& out, const CommonOptions& each) {
      ProjectArgs b = *a;
      b.in = in, b.out = out;
      run_project(b, each);
    });
  });
}

void register_train(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* c = app.add_subcommand("train", "Train the pose, velocity and acceleration fields and write a model file");
  c->add_option("--data", a->data, "Data directories (default: $NRMF_DATA or ../shared/data)");
  c->add_option("--out", a->out, "Model file to write (.h5)")->required();
  c->add_option("--cache", a->cache, "Target cache (default: OUT.targets.h5)");
  c->add_option("--samples", a->samples, "Noisy samples per field")->capture_default_str();
  c->add_option("--steps", a->steps, "Optimiser steps per field")->capture_default_str();
  c->add_option("--batch", a->batch, "Batch size (half noisy, half clean)")->capture_default_str();
  c->add_option("--lr", a->lr, "Peak learning rate")->capture_default_str();
  c->add_option("--skeleton", a->skeleton, "Body of AMASS .npz files in the data (BODY.bvh or SMPL_MODEL.npz); without it only .bvh are read");
  c->add_option("--checkpoint-every", a->checkpoint_every, "Steps between checkpoints (OUT.<field>.ckpt.h5)")->capture_default_str();
  c->add_flag("--resume", a->resume, "Continue from the checkpoints beside OUT");
  add_common_options(c, o);
  c->callback([a, &o] {
    std::string cmd = "nrmf train";
    for (const auto& d : a->data) cmd += " --data " + d;
    cmd += " --out " + a->out + " --samples " + std::to_string(a->samples) + " --steps " + std::to_string(a->steps) +
           " --batch " + std::to_string(a->batch) + " --seed " + std::to_string(o.seed);
    run_train(*a, o, cmd);
  });
}

void register_score(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<ScoreArgs>();
  CLI::App* c = app.add_subcommand("score", "Per-frame pose, velocity and acceleration field values of a BVH motion");
  c->add_option("--in", a->in, "Motion (canonical, CMU or Bandai BVH)")->required();
  c->add_option("--out", a->out, "CSV: frame,pose,velocity,acceleration")->required();
  c->add_flag("--force", a->force, "Batch runs: redo inputs whose output exists");
  add_common_options(c, o);
  c->callback([a, &o] {
    if (!is_batch_input(a->in)) return run_score(*a, o);
    run_batch("score", a->in, a->out, {".bvh", ".npz"}, ".csv", a->force, o, [a](const std::string& in, const std::string& out, const CommonOptions& each) {
      ScoreArgs b = *a;
      b.in = in, b.out = out;
      run_score(b, each);
    });
  });
}

}  // namespace nrmf::cli
