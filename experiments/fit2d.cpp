// Experiment: monocular fitting (3DPW-style refinement on our validation split). Per
// 90-frame window: a frontal pinhole camera 6 m away, keypoints projected from the ground truth
// with 2 px noise and 10 % dropped, and a per-frame 3-D "regressor" estimate = ground truth +
// 5 cm per-joint jitter + a 10 cm per-frame depth error. Rows: the initial estimate, data only
// (reprojection + pull to the estimate + smoothness), + pose prior, + velocity prior, full, the window
// prior alone and the full fit without it.
// Metrics: MPJPE (mm), PA-MPJPE (mm, per-frame similarity alignment), Acc Err (m/s^2) of the
// global joints and of the joints relative to the pelvis (3DPW's protocol), root translation error (mm).
// Usage: build/fit2d_experiment [WINDOWS] [DATA_DIR] [RESULTS_DIR] [key=value ...]
//   keys override tto::Fit2dOptions: w_rotation_prior, w_smooth, w_window, window_stride, w_score,
//   score_sigma_start, score_sigma_end,
//   window_reframe, w_pose, w_velocity, w_acceleration, metric*, iterations, ik, init_sigma, lr_scale (all
//   three learning rates times it); quick=1 runs the no-prior, full and full + trajectory rows only.
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "experiment_support.hpp"
#include "host/motion/states.hpp"
#include "host/model/backend.hpp"
#include "host/dataset/dataset.hpp"
#include "host/io/text_file.hpp"
#include "host/tto/fit2d.hpp"

using namespace nrmf;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {

constexpr int J = kCanonicalJoints, W = 90;

double pa_mpjpe(const std::vector<Vector3d>& a, const std::vector<Vector3d>& b) {
  double s = 0;
  for (int t = 0; t < W; ++t) {
    Eigen::Matrix<double, 3, J> A, B;
    for (int j = 0; j < J; ++j) A.col(j) = a[size_t(t) * J + j], B.col(j) = b[size_t(t) * J + j];
    const Vector3d ma = A.rowwise().mean(), mb = B.rowwise().mean();
    A.colwise() -= ma, B.colwise() -= mb;
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(B * A.transpose(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
    const Eigen::Matrix3d R = svd.matrixU() * D * svd.matrixV().transpose();
    const Vector3d sv = svd.singularValues();
    const double scale = (sv(0) * D(0, 0) + sv(1) * D(1, 1) + sv(2) * D(2, 2)) / A.squaredNorm();
    for (int j = 0; j < J; ++j) s += (scale * R * A.col(j) - B.col(j)).norm();
  }
  return 1000 * s / (W * J);
}

struct Row {
  double mpjpe = 0, pa = 0, acc = 0, acc_aligned = 0, trans = 0, seconds = 0;
  int n = 0;
  double rot = 0, leaf = 0, f = 0;  // rows with a fitted motion: rotations as in the denoise experiment
  // The velocity and acceleration fields' mean values on the output, and the mean per-joint speed
  // and acceleration of its 21 local rotations (rad/s, rad/s^2): where the fields read low while
  // the rotations move fast, the fit has found states the fields wrongly call plausible.
  double fv = 0, fa = 0, speed = 0, accel = 0;
  int nr = 0;
};

struct FieldMeans {
  double pose = 0, velocity = 0, acceleration = 0, speed = 0, accel = 0;
};

FieldMeans field_means(const Model& model, const FieldSet& fields, const Motion& m) {
  const FrameScores s = score_motion(model, fields, m);
  auto mean = [](const auto& v) {
    double a = 0;
    for (const auto& x : v) a += double(x) / double(v.size());
    return v.empty() ? 0.0 : a;
  };
  auto mean_norm = [](const std::vector<Vector3d>& v) {
    double a = 0;
    for (const auto& x : v) a += x.norm() / double(v.size());
    return v.empty() ? 0.0 : a;
  };
  const MotionStates st = compute_states(m);
  return {mean(s.pose), mean(s.velocity), mean(s.acceleration), mean_norm(st.omega), mean_norm(st.acc)};
}

void add_rotations(Row& r, const Model& model, const FieldSet& fields, const Motion& pred, const Motion& gt) {
  const std::vector<double> e = experiments::global_rotation_error_deg(pred, gt);
  double inner = 0, leaves = 0;
  int ni = 0;
  for (int j = 0; j < J; ++j) {
    if (experiments::has_child(model.skeleton, j))
      inner += e[size_t(j)], ++ni;
    else
      leaves += e[size_t(j)];
  }
  const FieldMeans m = field_means(model, fields, pred);
  r.rot += inner / ni, r.leaf += leaves / (J - ni), r.f += m.pose, r.fv += m.velocity, r.fa += m.acceleration, r.speed += m.speed,
      r.accel += m.accel, ++r.nr;
}

void add(Row& r, const std::vector<Vector3d>& p, const std::vector<Vector3d>& g, double sec) {
  double tr = 0;
  for (int t = 0; t < W; ++t) tr += (p[size_t(t) * J] - g[size_t(t) * J]).norm();
  r.mpjpe += experiments::mpjpe_mm(p, g), r.pa += pa_mpjpe(p, g), r.acc += experiments::acc_error(p, g, W, J), r.trans += 1000 * tr / W;
  // 3DPW's Acc Err (as VIBE and the refinement papers compute it): the joints relative to the pelvis.
  std::vector<Vector3d> pa_rel(p.size()), ga_rel(g.size());
  for (size_t k = 0; k < p.size(); ++k) pa_rel[k] = p[k] - p[k / J * J], ga_rel[k] = g[k] - g[k / J * J];
  r.acc_aligned += experiments::acc_error(pa_rel, ga_rel, W, J);
  r.seconds += sec, ++r.n;
}

}  // namespace

int main(int argc, char** argv) {
  const int max_windows = argc > 1 ? std::atoi(argv[1]) : 12;
  const std::string data = experiments::data_dir_arg(argc, argv, 2);
  const std::string out_dir = experiments::arg_or(argc, argv, 3, "results/fit2d");
  tto::Fit2dOptions tuned;
  bool quick = false;  // quick=1: only the no-prior and full rows (for searches)
  if (!experiments::apply_overrides(argc, argv, 4, "fit2d_experiment",
                                    {{"w_rotation_prior", [&](double x) { tuned.priors.weights.rotation = x; }},
                                     {"w_smooth", [&](double x) { tuned.w_smooth = x; }},
                                     {"w_window", [&](double x) { tuned.priors.weights.window = x; }},
                                     {"w_trajectory", [&](double x) { tuned.priors.weights.trajectory = x; }},
                                     {"w_score", [&](double x) { tuned.priors.weights.score = x; }},
                                     {"training_body", [&](double x) { tuned.priors.training_body = x != 0; }},
                                     {"score_sigma_start", [&](double x) { tuned.priors.score_sigma_start = x; }},
                                     {"score_sigma_end", [&](double x) { tuned.priors.score_sigma_end = x; }},
                                     {"trajectory_stride", [&](double x) { tuned.priors.trajectory_stride = int(x); }},
                                     {"w_pose", [&](double x) { tuned.priors.weights.pose = x; }},
                                     {"w_velocity", [&](double x) { tuned.priors.weights.velocity = x; }},
                                     {"w_acceleration", [&](double x) { tuned.priors.weights.acceleration = x; }},
                                     {"window_stride", [&](double x) { tuned.priors.window_stride = int(x); }},
                                     {"window_reframe", [&](double x) { tuned.priors.window_reframe = int(x); }},
                                     {"metric", [&](double x) { tuned.priors.metric.max_iterations = int(x); }},
                                     {"metric_cost", [&](double x) { tuned.priors.metric.rotation_cost = x; }},
                                     {"metric_sigma", [&](double x) { tuned.priors.metric.temporal_sigma = x; }},
                                     {"metric_eta", [&](double x) { tuned.priors.metric.eta = x; }},
                                     {"metric_tolerance", [&](double x) { tuned.priors.metric.tolerance = x; }},
                                     {"iterations", [&](double x) { tuned.iterations = int(x); }},
                                     {"ik", [&](double x) { tuned.ik_iterations = int(x); }},
                                     {"init_sigma", [&](double x) { tuned.init_sigma = x; }},
                                     {"lr_scale", [&](double x) { tuned.lr_rotation *= x, tuned.lr_root *= x, tuned.lr_bone *= x; }},
                                     {"quick", [&](double x) { quick = x != 0; }}}))
    return 2;
  try {
    const Model model = load_model(experiments::model_path());
    const FieldSet fields = cpu_field_set(model);
    const auto trials = experiments::evaluation_trials(data);
    const std::vector<std::vector<Vector3d>> gts = experiments::validation_windows(trials, W, max_windows);
    const char* names[] = {"initial per-frame estimate",
                           "data only (no prior)",
                           "+ pose prior",
                           "+ velocity prior",
                           "+ acceleration prior (pose + acceleration)",
                           "NRMF (full)",
                           "velocity prior only",
                           "acceleration prior only",
                           "2-D alone: start from the keypoints",
                           "2-D alone: NRMF (full)",
                           "NRMF (full) with the canonical rest directions (not fitted)",
                           "NRMF (full) with the oracle-coverage model (bound)",
                           "2-D alone, known height (--height): NRMF (full)",
                           "2-D alone, known bones (--bones): NRMF (full)",
                           "NRMF (full) without the bone-length noise correction",
                           "NRMF (full) without the rotation prior (the field's fibre projection instead)",
                           "window prior only",
                           "NRMF (full) without the window prior (the three fields and the window denoiser)",
                           "no smoothness term: data only",
                           "no smoothness term: pose prior only",
                           "no smoothness term: velocity prior only",
                           "no smoothness term: acceleration prior only",
                           "no smoothness term: pose prior only at weight 1",
                           "no smoothness term: velocity prior only at weight 1",
                           "no smoothness term: acceleration prior only at weight 1",
                           "no smoothness term: pose prior only at weight 10",
                           "no smoothness term: velocity prior only at weight 10",
                           "no smoothness term: acceleration prior only at weight 10",
                           "NRMF (full) without the pose projection in the joints' metric (after the fit)",
                           "the classical priors alone (rotation + window, no field)",
                           "NRMF (full) without the rotation prior",
                           "NRMF (full) + the trajectory field",
                           "the trajectory field alone (--priors trajectory)"};
    constexpr int kRows = 33;
    Model oracle_model;
    const bool have_oracle = experiments::load_oracle_model(oracle_model);
    const FieldSet oracle_fields = cpu_field_set(have_oracle ? oracle_model : model);
    // Rows 1..7, 16 and 17: which priors are on (pose, velocity, acceleration, window). Rows 18..21
    // repeat the single-field rows without the smoothness term, the paper's ablation setting (its
    // refinement has no hand-made temporal term, so a field that cuts Acc Err shows there); rows
    // 22..27 again with every field at one weight sized for that setting (1, 10: the defaults, 0.05,
    // were chosen beside the smoothness term).
    std::vector<std::pair<int, std::string>> prior_rows = {{1, "none"},
                                                           {2, "pose"},
                                                           {3, "pose,velocity"},
                                                           {4, "pose,acceleration"},
                                                           {5, "pose,velocity,acceleration,window,score"},
                                                           {6, "velocity"},
                                                           {7, "acceleration"},
                                                           {16, "window"},
                                                           {17, "pose,velocity,acceleration,score"},
                                                           {18, "none"},
                                                           {19, "pose"},
                                                           {20, "velocity"},
                                                           {21, "acceleration"},
                                                           {22, "pose"},
                                                           {23, "velocity"},
                                                           {24, "acceleration"},
                                                           {25, "pose"},
                                                           {26, "velocity"},
                                                           {27, "acceleration"},
                                                           {29, "rotation,window"},
                                                           {30, "pose,velocity,acceleration,window,score"},
                                                           {31, "pose,rotation,velocity,acceleration,window,score,trajectory"},
                                                           {32, "trajectory"}};
    const std::vector<Motion> gms = experiments::validation_motions(trials, W, max_windows);
    Row rows[kRows];
    for (size_t w = 0; w < gts.size(); ++w) {
      const auto& g = gts[w];
      std::mt19937_64 rng(500 + w);
      const experiments::Fit2dCorruption corrupted = experiments::corrupt_for_fit2d(g, W, rng);
      const Camera& cam = corrupted.cam;
      const std::vector<double>& kp = corrupted.keypoints;
      const std::vector<Vector3d>& init = corrupted.init;
      add(rows[0], init, g, 0);
      for (const auto& [r, on] : prior_rows) {
        if ((quick && r != 1 && r != 5 && r != 31) || (r >= 31 && model.trajectory.empty())) continue;
        tto::Fit2dOptions o = tuned;
        if (r >= 31) experiments::weigh_trajectory(o.priors);
        // Rows 29 and 30 name the rotation prior as --priors does; the older rows keep their meaning.
        if (r >= 29)
          o.priors.use = tto::parse_priors(on);
        else
          experiments::set_ablation(o.priors, on);
        if (r >= 18) o.w_smooth = 0;
        if (r >= 22) o.priors.weights.pose = o.priors.weights.velocity = o.priors.weights.acceleration = r < 25 ? 1.0 : 10.0;
        const auto t0 = std::chrono::steady_clock::now();
        const auto res = tto::fit2d(model, fields, cam, kp, init, W, o);
        add(rows[r], res.joints, g, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        add_rotations(rows[r], model, fields, res.motion, gms[w]);
      }
      if (quick) continue;
      // No per-frame 3-D estimate: what `nrmf fit2d` does without --init.
      const auto start = tto::joints_from_keypoints(model.skeleton, cam, kp, W);
      add(rows[8], start, g, 0);
      tto::Fit2dOptions alone = tuned;
      alone.init_mask = tto::pelvis_only_mask(W);
      alone.priors.weights.window = 0;  // as tto::fit2d_start sets it without a 3-D estimate
      alone.fit_bones = false;
      const auto t0 = std::chrono::steady_clock::now();
      const auto res = tto::fit2d(model, fields, cam, kp, start, W, alone);
      add(rows[9], res.joints, g, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      add_rotations(rows[9], model, fields, res.motion, gms[w]);
      {
        tto::Fit2dOptions canonical = tuned;
        canonical.fit_rest = false;
        const auto t1 = std::chrono::steady_clock::now();
        const auto cr = tto::fit2d(model, fields, cam, kp, init, W, canonical);
        add(rows[10], cr.joints, g, std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
        add_rotations(rows[10], model, fields, cr.motion, gms[w]);
      }
      // 2-D alone with the scale given: the ground truth's height in the canonical rest (its bones
      // on the model's rest directions, as --height means it), or its bones.
      for (int k = 0; k < 2; ++k) {
        const Skeleton truth_body = model.skeleton.with_bone_lengths(gms[w].skeleton.bone_lengths());
        const Skeleton body = k == 0 ? tto::body_with_height(model.skeleton, truth_body.rest_height()) : truth_body;
        tto::Fit2dOptions known = alone;
        known.bones = body.bone_lengths();
        const auto t1 = std::chrono::steady_clock::now();
        const auto kr = tto::fit2d(model, fields, cam, kp, tto::joints_from_keypoints(body, cam, kp, W), W, known);
        add(rows[12 + k], kr.joints, g, std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
        add_rotations(rows[12 + k], model, fields, kr.motion, gms[w]);
      }
      for (int k = 0; k < 3; ++k) {
        tto::Fit2dOptions ab = tuned;
        if (k == 0)
          ab.debias_bones = false;
        else if (k == 1)
          ab.priors.rotation_fit_iterations = 0, ab.priors.fibre_iterations = 10;
        else
          ab.priors.metric.max_iterations = 0;
        const auto t1 = std::chrono::steady_clock::now();
        const auto ar = tto::fit2d(model, fields, cam, kp, init, W, ab);
        const int row = k < 2 ? 14 + k : 28;
        add(rows[row], ar.joints, g, std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
        add_rotations(rows[row], model, fields, ar.motion, gms[w]);
      }
      if (have_oracle) {
        const auto t1 = std::chrono::steady_clock::now();
        const auto orc = tto::fit2d(oracle_model, oracle_fields, cam, kp, init, W, tuned);
        add(rows[11], orc.joints, g, std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
        add_rotations(rows[11], model, fields, orc.motion, gms[w]);
      }
      std::fprintf(stderr, "window %zu/%zu\n", w + 1, gts.size());
    }
    std::string md =
        "# Monocular fitting (" + experiments::split_label() + ", 3DPW-style refinement)\n\nCommand: `build/fit2d_experiment " +
        std::to_string(max_windows) + experiments::split_args() + "`. " + std::to_string(gts.size()) +
        " windows of 90 frames; frontal camera (f = 1000 px) 6 m away; keypoints with 2 px noise, 10 % dropped; "
        "initial estimate = ground truth + 5 cm per-joint jitter + 10 cm per-frame depth error. Options: the "
        "defaults of `tto::Fit2dOptions`, prior terms switched on row by row. The 2-D-alone rows use no 3-D estimate "
        "(`nrmf fit2d` without --init): a rest body placed and turned per frame from the keypoints, the model's bone "
        "lengths (or, in the known-height and known-bones rows, the ground truth's rest height or bone lengths, as "
        "`--height` and `--bones` give them), and a pull on the pelvis only." +
        (have_oracle ? std::string(" Oracle-coverage row: the full fit with the model of `") + experiments::kOracleCommand + "`."
                     : std::string()) +
        "\n\n"
        "Rotations as in results/denoise: mean global-rotation error over the 17 joints with a child and over the 5 "
        "leaves, and the output's mean pose f.\n\n"
        "| method | MPJPE (mm) | PA-MPJPE (mm) | Acc Err (m/s^2) | Acc Err, pelvis-aligned (m/s^2) | root translation error (mm) | "
        "rot err, 17 joints (deg) | rot err, leaves (deg) | pose f | velocity f | acceleration f | rotation speed (rad/s) | "
        "rotation accel (rad/s^2) | runtime per clip (s) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::string csv =
        "method,mpjpe_mm,pa_mpjpe_mm,acc_err,acc_err_aligned,trans_mm,rot_err_deg,leaf_rot_err_deg,pose_f,velocity_f,acceleration_f,"
        "rotation_speed,rotation_accel,seconds\n";
    for (int r = 0; r < kRows; ++r) {
      const Row& x = rows[r];
      if (x.n == 0) continue;
      char line[512];
      char rot[192] = "| - | - | - | - | - | - | -", rot_csv[160] = ",,,,,,";
      if (x.nr) {
        std::snprintf(rot, sizeof rot, "| %.1f | %.1f | %.4f | %.4f | %.4f | %.2f | %.1f", x.rot / x.nr, x.leaf / x.nr, x.f / x.nr,
                      x.fv / x.nr, x.fa / x.nr, x.speed / x.nr, x.accel / x.nr);
        std::snprintf(rot_csv, sizeof rot_csv, "%.3f,%.3f,%.5f,%.5f,%.5f,%.3f,%.2f", x.rot / x.nr, x.leaf / x.nr, x.f / x.nr, x.fv / x.nr,
                      x.fa / x.nr, x.speed / x.nr, x.accel / x.nr);
      }
      std::snprintf(line, sizeof line, "| %s | %.2f | %.2f | %.2f | %.2f | %.2f %s | %.3f |\n", names[r], x.mpjpe / x.n, x.pa / x.n,
                    x.acc / x.n, x.acc_aligned / x.n, x.trans / x.n, rot, x.seconds / x.n);
      md += line;
      std::snprintf(line, sizeof line, "%s,%.4f,%.4f,%.4f,%.4f,%.4f,%s,%.4f\n", names[r], x.mpjpe / x.n, x.pa / x.n, x.acc / x.n,
                    x.acc_aligned / x.n, x.trans / x.n, rot_csv, x.seconds / x.n);
      csv += line;
    }
    // The fit2d floors: the full fit against --priors none, and which single prior cuts Acc Err most.
    const Row &none = rows[1], &full = rows[5];
    if (rows[29].n && rows[30].n && rows[17].n) {
      // The share of each part: the learned priors (the three fields and the window denoiser) on
      // top of the classical priors, and each classical prior on top of everything else.
      char share[640];
      auto mm = [&](int r) { return rows[r].mpjpe / rows[r].n; };
      std::snprintf(share, sizeof share,
                    "\nThe share of each part (MPJPE): the learned priors (the three fields and the window denoiser) add %.2f mm on top of "
                    "the classical priors (%.2f mm with "
                    "the rotation and window priors alone, %.2f mm with everything); on top of the rest, the rotation prior adds "
                    "%.2f mm and the window prior %.2f mm.\n",
                    mm(29) - mm(5), mm(29), mm(5), mm(30) - mm(5), mm(17) - mm(5));
      md += share;
    }
    const int singles[3] = {2, 6, 7}, bare[3] = {19, 20, 21};
    int best_single = 2, best_bare = 19, best_single_aligned = 2, best_bare_aligned = 19;
    for (int r : singles) {
      if (rows[r].acc / rows[r].n < rows[best_single].acc / rows[best_single].n) best_single = r;
      if (rows[r].acc_aligned / rows[r].n < rows[best_single_aligned].acc_aligned / rows[best_single_aligned].n) best_single_aligned = r;
    }
    for (int r : bare) {
      if (rows[r].n && rows[r].acc / rows[r].n < rows[best_bare].acc / rows[best_bare].n) best_bare = r;
      if (rows[r].n && rows[r].acc_aligned / rows[r].n < rows[best_bare_aligned].acc_aligned / rows[best_bare_aligned].n)
        best_bare_aligned = r;
    }
    // How far the lowest single-prior row is below the next, and below the data term alone.
    double next_single = INFINITY;
    for (int r : singles)
      if (r != best_single) next_single = std::min(next_single, rows[r].acc / rows[r].n);
    char line[900];
    std::snprintf(line, sizeof line,
                  "\nFull NRMF vs `--priors none`: %.1f %% lower MPJPE (floor 5 %%: %s). Among the single-prior rows the lowest Acc Err "
                  "is %s's (%.2f m/s^2, %.2f below the next single prior and %.2f below the data term alone; the paper finds the "
                  "velocity prior's: %s; the window prior alone: %.2f). The three fields "
                  "without the window prior: %.1f %% lower MPJPE than `--priors none`. Rotations: %.1f deg with the priors against %.1f "
                  "without, pose f %.4f against %.4f.\n",
                  100 * (1 - (full.mpjpe / full.n) / (none.mpjpe / none.n)),
                  full.mpjpe / full.n <= 0.95 * none.mpjpe / none.n ? "met" : "missed", names[best_single],
                  rows[best_single].acc / rows[best_single].n, next_single - rows[best_single].acc / rows[best_single].n,
                  none.acc / none.n - rows[best_single].acc / rows[best_single].n, best_single == 6 ? "holds" : "does not hold",
                  rows[16].n ? rows[16].acc / rows[16].n : std::nan(""),
                  rows[17].n ? 100 * (1 - (rows[17].mpjpe / rows[17].n) / (none.mpjpe / none.n)) : std::nan(""), full.rot / full.nr,
                  none.rot / none.nr, full.f / full.nr, none.f / none.nr);
    md += line;
    std::snprintf(line, sizeof line,
                  "With the joints relative to the pelvis (3DPW's Acc Err, which leaves out the root's depth jitter no field sees): "
                  "the lowest among the single-prior rows is %s's (%.2f m/s^2; pose %.2f, velocity %.2f, acceleration %.2f): the paper's "
                  "finding %s.\n",
                  names[best_single_aligned], rows[best_single_aligned].acc_aligned / rows[best_single_aligned].n,
                  rows[2].acc_aligned / rows[2].n, rows[6].acc_aligned / rows[6].n, rows[7].acc_aligned / rows[7].n,
                  best_single_aligned == 6 ? "holds" : "does not hold");
    md += line;
    if (rows[18].n) {
      std::snprintf(line, sizeof line,
                    "Without the smoothness term (the paper's setting): data only %.2f m/s^2; the lowest Acc Err among the single "
                    "fields is %s's (%.2f; pose %.2f, velocity %.2f, acceleration %.2f): the paper's finding %s there.\n",
                    rows[18].acc / rows[18].n, names[best_bare], rows[best_bare].acc / rows[best_bare].n, rows[19].acc / rows[19].n,
                    rows[20].acc / rows[20].n, rows[21].acc / rows[21].n, best_bare == 20 ? "holds" : "does not hold");
      md += line;
      std::snprintf(line, sizeof line,
                    "Without the smoothness term, pelvis-aligned: data only %.2f m/s^2, pose %.2f, velocity %.2f, acceleration %.2f: the "
                    "paper's finding %s there.\n",
                    rows[18].acc_aligned / rows[18].n, rows[19].acc_aligned / rows[19].n, rows[20].acc_aligned / rows[20].n,
                    rows[21].acc_aligned / rows[21].n, best_bare_aligned == 20 ? "holds" : "does not hold");
      md += line;
    }
    for (int first : {22, 25}) {
      if (!rows[first].n) continue;
      auto acc = [&](int r, bool aligned) { return (aligned ? rows[r].acc_aligned : rows[r].acc) / rows[r].n; };
      auto best = [&](bool aligned) {
        int b = first;
        for (int r = first + 1; r < first + 3; ++r)
          if (acc(r, aligned) < acc(b, aligned)) b = r;
        return b;
      };
      std::snprintf(line, sizeof line,
                    "Without the smoothness term, every field at weight %d: Acc Err pose %.2f, velocity %.2f, acceleration %.2f m/s^2 "
                    "(pelvis-aligned %.2f, %.2f, %.2f): the paper's finding %s (pelvis-aligned: %s).\n",
                    first == 22 ? 1 : 10, acc(first, false), acc(first + 1, false), acc(first + 2, false), acc(first, true),
                    acc(first + 1, true), acc(first + 2, true), best(false) == first + 1 ? "holds" : "does not hold",
                    best(true) == first + 1 ? "holds" : "does not hold");
      md += line;
    }
    {
      // The same field values and rotation rates on the ground truth: what a fit the fields rightly
      // call plausible moves like.
      FieldMeans truth;
      for (const Motion& g : gms) {
        const FieldMeans m = field_means(model, fields, g);
        truth.velocity += m.velocity / gms.size(), truth.acceleration += m.acceleration / gms.size();
        truth.speed += m.speed / gms.size(), truth.accel += m.accel / gms.size();
      }
      const Row &d = rows[1], &v = rows[6], &nd = rows[18], &bv = rows[20], &ba = rows[21];
      // The fields tell when lowering them slows the rotations towards the truth's.
      const bool slower =
          v.speed / v.nr < d.speed / d.nr && bv.nr && ba.nr && bv.speed / bv.nr < nd.speed / nd.nr && ba.accel / ba.nr < nd.accel / nd.nr;
      const char* verdict = slower ? "lowering the temporal fields slows the rotations towards the truth's, with and without the "
                                     "smoothness term."
                                   : "the fit finds states far outside the data that the fields score as plausible, so lowering "
                                     "their values does not lower the jitter.";
      std::snprintf(
          line, sizeof line,
          "What the temporal fields do to the rotations: the ground truth's local rotations turn at %.2f rad/s and accelerate at %.1f "
          "rad/s^2 (velocity f %.4f, acceleration f %.4f). Data only: %.2f rad/s, %.1f rad/s^2 (f %.4f, %.4f); with the velocity "
          "prior %.2f rad/s, %.1f rad/s^2 while its f falls to %.4f. Without the smoothness term the velocity prior alone takes "
          "its f to %.4f at %.2f rad/s, and the acceleration prior alone its f to %.4f at %.1f rad/s^2 (data only %.2f "
          "rad/s, %.1f rad/s^2): %s\n",
          truth.speed, truth.accel, truth.velocity, truth.acceleration, d.speed / d.nr, d.accel / d.nr, d.fv / d.nr, d.fa / d.nr,
          v.speed / v.nr, v.accel / v.nr, v.fv / v.nr, bv.nr ? bv.fv / bv.nr : std::nan(""), bv.nr ? bv.speed / bv.nr : std::nan(""),
          ba.nr ? ba.fa / ba.nr : std::nan(""), ba.nr ? ba.accel / ba.nr : std::nan(""), nd.speed / nd.nr, nd.accel / nd.nr, verdict);
      md += line;
    }
    if (have_oracle)
      md += experiments::oracle_verdict("fit2d MPJPE", none.mpjpe / none.n, full.mpjpe / full.n, rows[11].mpjpe / rows[11].n,
                                        0.05 * none.mpjpe / none.n, "mm");
    fs::create_directories(out_dir);
    md += experiments::tuning_note("fit2d");
    md +=
        "The window denoiser's weight and noise levels (w_score 1, 5 to 1 cm) and init_sigma were chosen on the disjoint tuning part "
        "(results/fit2d/disjoint_tune/).\n";
    io::write_file_atomic(out_dir + "/summary.md", md);
    io::write_file_atomic(out_dir + "/metrics.csv", csv);
    io::write_file_atomic(out_dir + "/config.json",
                          nlohmann::json({{"windows", gts.size()}, {"frames", W}, {"data", data}}).dump(2) + "\n");
    std::fputs(md.c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fit2d_experiment: error: %s\n", e.what());
    return 1;
  }
}
