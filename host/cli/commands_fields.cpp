// `nrmf train` (data -> model file), `nrmf score` (per-frame field values) and `nrmf project`
// (RMF-Grad of every frame), DESIGN §4.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "host/cli/batch.hpp"
#include "host/cli/cli.hpp"
#include "host/cli/task_io.hpp"
#include "host/model/scoring.hpp"
#include "host/training/train_model.hpp"
#include "host/import/import.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/motion_formats.hpp"
#include "kernels/error.hpp"
#include "kernels/parallel/cluster.hpp"
#include "kernels/projection/metric_projection.hpp"
#include "kernels/projection/rmf_grad.hpp"

namespace nrmf::cli {

namespace {

struct TrainArgs {
  std::vector<std::string> data, task_states, task_state_fields = {"pose", "velocity", "acceleration"};
  std::string out, cache, skeleton, split = "trials";
  long samples = 200000;
  int steps = 3000, batch = 2048, checkpoint_every = 250, trajectory_steps = -1, denoiser_steps = -1;
  double lr = 1e-3;
  bool resume = false, oracle_coverage = false, shard_index = false;
  std::vector<double> motion_scales = NoiseConfig().motion_scales;
  double max_joint_speed = 0;
  double theta_jitter = NoiseConfig().theta_jitter;
};

void run_train(const TrainArgs& a, const CommonOptions& o, const std::string& cmdline) {
  apply_common_options(o);
  require_output("--out", a.out, ".h5");
  if (a.samples < 1 || a.steps < 1 || a.batch < 2 || a.checkpoint_every < 1)
    throw Error("--samples, --steps, --batch and --checkpoint-every must be positive");
  TrainModelOptions t;
  t.split = parse_split(a.split);
  t.data_dirs = a.data.empty() ? std::vector<std::string>{default_data_dir()} : a.data;
  t.out = a.out;
  t.cache = a.cache;
  t.samples = a.samples;
  t.train.steps = a.steps;
  if (a.trajectory_steps < -1) throw Error("--trajectory-steps must be 0 (none) or a positive count");
  t.trajectory_steps = a.trajectory_steps < 0 ? a.steps : a.trajectory_steps;
  if (a.denoiser_steps < -1) throw Error("--denoiser-steps must be 0 (none) or a positive count");
  t.denoiser_steps = a.denoiser_steps < 0 ? a.steps : a.denoiser_steps;
  t.train.batch_noisy = a.batch / 2;
  t.train.batch_clean = a.batch - a.batch / 2;
  t.train.lr_max = a.lr;
  t.train.resume = a.resume;
  t.train.checkpoint_every = a.checkpoint_every;
  t.amass_skeleton = a.skeleton;
  t.oracle_coverage = a.oracle_coverage;
  t.task_states = a.task_states;
  t.task_state_fields = {false, false, false};
  for (const auto& f : a.task_state_fields) {
    int k = 0;
    while (k < 3 && f != field_name(FieldKind(k))) ++k;
    if (k == 3) throw Error("--task-state-fields: '" + f + "' is not one of pose, velocity, acceleration");
    t.task_state_fields[size_t(k)] = true;
  }
  t.shard_index = a.shard_index;
  for (double x : a.motion_scales)
    if (!(x > 0) || !std::isfinite(x)) throw Error("--motion-scales: every scale must be a positive number");
  if (a.motion_scales.empty()) throw Error("--motion-scales needs at least one scale");
  t.noise.motion_scales = a.motion_scales;
  if (!(a.max_joint_speed >= 0) || !std::isfinite(a.max_joint_speed)) throw Error("--max-joint-speed must be a non-negative number");
  t.max_joint_speed = a.max_joint_speed;
  if (!(a.theta_jitter >= 0) || !std::isfinite(a.theta_jitter)) throw Error("--theta-jitter must be a non-negative number");
  t.noise.theta_jitter = a.theta_jitter;
  t.seed = o.seed;
  t.command = cmdline;
  std::array<FieldTrainReport, 3> rep;
  const Model m = train_model(t, &rep);
  // Rank 0 alone writes the model, the checkpoints and the metrics (docs/scale.md).
  if (parallel::cluster_rank() != 0) return;
  nlohmann::json metrics = {{"command", "train"}, {"model", a.out}, {"ranks", parallel::cluster_size()}, {"provenance", m.provenance}};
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
  std::string in, out, map;
  InputFrameArgs frame;
  bool force = false;
};

void run_score(const ScoreArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_output("--out", a.out, ".csv");
  const auto t0 = std::chrono::steady_clock::now();
  const Model model = load_model_option(o);
  const Motion motion = read_motion(a.in, a.map, a.frame);
  const Backend backend = open_backend(o);
  const auto t1 = std::chrono::steady_clock::now();
  const FrameScores s = score_motion(model, backend.fields(model), motion);
  const auto t2 = std::chrono::steady_clock::now();
  std::string csv = "frame,pose,velocity,acceleration\n";
  char line[128];
  for (int t = 0; t < motion.frames; ++t) {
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
  write_metrics(o,
                {{"command", "score"},
                 {"frames", motion.frames},
                 {"backend", backend.name()},
                 {"device", backend.device()},
                 {"mean_pose", motion.frames ? mp / motion.frames : 0.0},
                 {"timings_s",
                  {{"load", std::chrono::duration<double>(t1 - t0).count()}, {"score", std::chrono::duration<double>(t2 - t1).count()}}}});
}

struct ProjectArgs {
  std::string in, out, map, rule = "group";
  InputFrameArgs frame;
  bool force = false;
  // A gentler step than the library's (alpha 1), and time to arrive: on denoised CMU 07_05 the
  // mean pose f went 0.16 -> 0.23 with alpha 1 (each first step overshoots) and 0.16 -> 0.12 with
  // 0.25; on the 9 denoised validation clips of results/project, alpha 0.25 / 0.1 / 0.07 / 0.05
  // with 30 / 300 / 400 / 600 iterations converged 39 / 88 / 90 / 91 % of the frames (converged
  // frames stop, so most take about 100 steps).
  ProjectionOptions opt = [] {
    ProjectionOptions p;
    p.alpha = 0.05, p.max_iterations = 600;
    return p;
  }();
  int iterations = 0;  // 0: the rule's own (600 for group and nrdf, 30 for joints)
};

void run_project(const ProjectArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_output("--out", a.out, ".bvh");
  const auto t0 = std::chrono::steady_clock::now();
  const Model model = load_model_option(o);
  Motion m = read_motion(a.in, a.map, a.frame);
  ProjectionOptions opt = a.opt;
  opt.rule = a.rule == "nrdf" ? PoseStepRule::Nrdf : PoseStepRule::Group;
  const int J = kModelledJoints;
  std::vector<Quatd> theta(size_t(m.frames) * J);
  for (int t = 0; t < m.frames; ++t)
    for (int j = 0; j < J; ++j) theta[size_t(t) * J + j] = m.rotation(t, j + 1);
  const Backend backend = open_backend(o);
  const auto t1 = std::chrono::steady_clock::now();
  const auto pose = backend.make(model.field(FieldKind::Pose), FieldKind::Pose);
  const bool joints = a.rule == "joints";
  if (a.iterations > 0) opt.max_iterations = a.iterations;
  // More steps and halvings than denoise's last step, which must fit its time: on a denoised
  // 300-frame CMU 01_06 clip, f 0.0326 -> 0.0275 with denoise's 10 steps and 3 halvings, 0.0102
  // with 30 and 8 (joints moved 0.03 and 0.23 mm; RMF-Grad's step, to 0.0014, moved them 11 mm).
  MetricProjectionOptions mo;
  mo.tolerance = opt.tolerance;
  mo.max_iterations = a.iterations > 0 ? a.iterations : 30;
  mo.backtracks = 8;
  // joints: the pose change that moves the joints least (kernels/projection/metric_projection),
  // which keeps a motion's joint positions; otherwise RMF-Grad, run where the evaluator's backend
  // runs it (on the device for Vulkan).
  std::vector<ProjectionResult> out = joints
                                          ? project_poses_in_position_metric(*pose, m.skeleton, m.local.data(), m.root.data(), m.frames, mo)
                                          : project_poses(*pose, theta.data(), m.frames, opt);
  // A frame whose projection ended above where it started keeps its input pose: the command
  // never returns a less plausible pose than it was given (the joints rule only takes steps
  // that lower f).
  int kept = 0;
  for (int t = 0; t < m.frames && !joints; ++t) {
    ProjectionResult& r = out[size_t(t)];
    if (r.f_final > r.f_initial) {
      r.f_final = r.f_initial;
      r.converged = r.f_initial <= opt.tolerance;
      ++kept;
      continue;
    }
    for (int j = 0; j < J; ++j) m.rotation(t, j + 1) = theta[size_t(t) * J + j];
  }
  const auto t2 = std::chrono::steady_clock::now();
  bvh::write(to_bvh(m), a.out);
  double f0 = 0, f1 = 0, iters = 0;
  int converged = 0, max_it = 0;
  for (const auto& r : out) {
    f0 += r.f_initial, f1 += r.f_final, iters += r.iterations;
    converged += r.converged;
    max_it = std::max(max_it, r.iterations);
  }
  const double n = std::max(1, m.frames);
  std::fprintf(stderr,
               "nrmf project: %d frames, pose field %.4f -> %.4f (mean), %d/%d converged, %.1f iterations on average, %d kept as given\n",
               m.frames, f0 / n, f1 / n, converged, m.frames, iters / n, kept);
  write_metrics(
      o, {{"command", "project"},
          {"frames", m.frames},
          {"rule", a.rule},
          {"backend", backend.name()},
          {"device", backend.device()},
          {"alpha", joints ? 0.0 : opt.alpha},
          {"tolerance", opt.tolerance},
          {"pose_f_mean_before", f0 / n},
          {"pose_f_mean_after", f1 / n},
          {"converged", converged},
          {"frames_kept_as_given", kept},
          {"iterations_mean", iters / n},
          {"iterations_max", max_it},
          {"timings_s",
           {{"load", std::chrono::duration<double>(t1 - t0).count()}, {"project", std::chrono::duration<double>(t2 - t1).count()}}}});
}

}  // namespace

void register_project(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<ProjectArgs>();
  CLI::App* c = app.add_subcommand("project", "Project every frame's pose onto the pose field's zero-level set (RMF-Grad)");
  c->add_option("--in", a->in, "Motion (canonical, CMU or Bandai BVH, or another skeleton with --map)")->required();
  add_map_option(c, a->map);
  add_input_frame_options(c, a->frame);
  c->add_option("--out", a->out, "Projected canonical BVH")->required();
  c->add_option("--rule", a->rule,
                "Pose step: group (exp map along the body-frame gradient), nrdf, or joints (the change that moves the joints "
                "least: keeps the motion's joint positions)")
      ->check(CLI::IsMember({"group", "nrdf", "joints"}))
      ->capture_default_str();
  c->add_option("--alpha", a->opt.alpha, "Step size factor (step = alpha * f per joint; group and nrdf)")->capture_default_str();
  c->add_option("--iterations", a->iterations, "Maximum iterations (0: 600 for group and nrdf, 30 for joints)")->capture_default_str();
  c->add_option("--tolerance", a->opt.tolerance, "Converged when f <= tolerance")->capture_default_str();
  c->add_flag("--force", a->force, "Batch runs: redo inputs whose output exists");
  add_common_options(c, o);
  c->callback([a, &o] {
    if (!is_batch_input(a->in)) return run_project(*a, o);
    run_batch("project", a->in, a->out, {".bvh", ".npz"}, ".bvh", a->force, o,
              [a](const std::string& in, const std::string& out, const CommonOptions& each) {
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
  c->add_option("--samples", a->samples, "Noisy samples per field")->capture_default_str()->check(CLI::PositiveNumber);
  c->add_option("--steps", a->steps, "Optimiser steps per field")->capture_default_str()->check(CLI::PositiveNumber);
  c->add_option("--batch", a->batch, "Batch size (half noisy, half clean)")->capture_default_str()->check(CLI::PositiveNumber);
  c->add_option("--trajectory-steps", a->trajectory_steps,
                "Optimiser steps of the trajectory field over windows of motion (default: --steps; 0: none)");
  c->add_option(
      "--denoiser-steps", a->denoiser_steps,
      "Optimiser steps of the window denoiser, the score model over 21-frame windows (default: --steps; 0: none; docs/method.md)");
  c->add_option("--lr", a->lr, "Peak learning rate")->capture_default_str();
  c->add_option("--skeleton", a->skeleton,
                "Body of AMASS .npz files in the data (BODY.bvh or SMPL_MODEL.npz); without it only .bvh are read");
  c->add_option("--checkpoint-every", a->checkpoint_every, "Steps between checkpoints (OUT.<field>.ckpt.h5)")->capture_default_str();
  c->add_flag("--resume", a->resume, "Continue from the checkpoints beside OUT");
  c->add_flag("--shard-index", a->shard_index,
              "Under mpirun: split the target search index over the ranks instead of one copy each (same targets)");
  c->add_option("--motion-scales", a->motion_scales,
                "Velocity and acceleration noise scales (comma list, x the data spread; docs/field-targets.md)")
      ->delimiter(',')
      ->capture_default_str();
  c->add_option("--max-joint-speed", a->max_joint_speed,
                "Leave out training states next to a frame in which a joint turns faster (rad/s; capture flips); 0: none")
      ->capture_default_str();
  c->add_option("--theta-jitter", a->theta_jitter,
                "Sigma (rad) of the conditioning poses' noise in the velocity and acceleration samples (docs/field-targets.md)")
      ->capture_default_str();
  c->add_option("--task-states", a->task_states,
                "HDF5 files of states the tasks wrote on training clips (experiments/mine_task_states.py), added to every "
                "field's samples with exact targets (hard negatives; repeatable)");
  c->add_option("--task-state-fields", a->task_state_fields, "Fields that train on the task states (comma list)")
      ->delimiter(',')
      ->capture_default_str();
  c->add_option("--split", a->split,
                "Which trials train (docs/dataset.md): trials (all but every eighth trial of each folder) or disjoint (all but "
                "the held-out subjects and styles and the tuning part); the priors come from the same trials")
      ->check(CLI::IsMember({"trials", "disjoint"}))
      ->capture_default_str();
  c->add_flag("--oracle-coverage", a->oracle_coverage,
              "Train on the validation split too (a bound on the priors' headroom for experiments, never a model to ship)");
  add_common_options(c, o);
  c->callback([a, &o] {
    std::string cmd = "nrmf train";
    for (const auto& d : a->data) cmd += " --data " + d;
    cmd += " --out " + a->out + " --samples " + std::to_string(a->samples) + " --steps " + std::to_string(a->steps) + " --batch " +
           std::to_string(a->batch) + " --seed " + std::to_string(o.seed);
    if (a->trajectory_steps >= 0) cmd += " --trajectory-steps " + std::to_string(a->trajectory_steps);
    if (a->denoiser_steps >= 0) cmd += " --denoiser-steps " + std::to_string(a->denoiser_steps);
    // A number as the user would type it back (%g: 0.5, 8, 30).
    auto number = [](double x) {
      char v[32];
      std::snprintf(v, sizeof v, "%g", x);
      return std::string(v);
    };
    if (a->motion_scales != NoiseConfig().motion_scales) {
      std::string list;
      for (double x : a->motion_scales) list += (list.empty() ? "" : ",") + number(x);
      cmd += " --motion-scales " + list;
    }
    if (a->max_joint_speed > 0) cmd += " --max-joint-speed " + number(a->max_joint_speed);
    if (a->theta_jitter != NoiseConfig().theta_jitter) cmd += " --theta-jitter " + number(a->theta_jitter);
    for (const auto& f : a->task_states) cmd += " --task-states " + f;
    if (!a->task_states.empty() && a->task_state_fields.size() != 3) {
      std::string list;
      for (const auto& f : a->task_state_fields) list += (list.empty() ? "" : ",") + f;
      cmd += " --task-state-fields " + list;
    }
    if (a->oracle_coverage) cmd += " --oracle-coverage";
    if (a->split != "trials") cmd += " --split " + a->split;
    run_train(*a, o, cmd);
  });
}

void register_score(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<ScoreArgs>();
  CLI::App* c = app.add_subcommand("score", "Per-frame pose, velocity and acceleration field values of a BVH motion");
  c->add_option("--in", a->in, "Motion (canonical, CMU or Bandai BVH, or another skeleton with --map)")->required();
  add_map_option(c, a->map);
  add_input_frame_options(c, a->frame);
  c->add_option("--out", a->out, "CSV: frame,pose,velocity,acceleration")->required();
  c->add_flag("--force", a->force, "Batch runs: redo inputs whose output exists");
  add_common_options(c, o);
  c->callback([a, &o] {
    if (!is_batch_input(a->in)) return run_score(*a, o);
    run_batch("score", a->in, a->out, {".bvh", ".npz"}, ".csv", a->force, o,
              [a](const std::string& in, const std::string& out, const CommonOptions& each) {
                ScoreArgs b = *a;
                b.in = in, b.out = out;
                run_score(b, each);
              });
  });
}

}  // namespace nrmf::cli
