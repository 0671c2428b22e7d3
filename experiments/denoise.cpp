// Experiment: denoising (HuMoR/NRMF protocol on our validation split): 90- and 60-frame
// windows at 30 fps, i.i.d. N(0, 4 cm) on every coordinate of the 22 joints; MPJPE (mm),
// acceleration error (m/s^2, a = (x_{t+1} - 2 x_t + x_{t-1}) fps^2) in global coordinates and foot
// skating; rows: noisy input, Gaussian and Savitzky-Golay smoothing (widths tuned here, on
// validation), IK only, data + smoothness, the pose prior only (NRDF-like), pose + velocity
// (T-NRDF-like), pose + acceleration (A-NRDF-like), full NRMF.
// Usage: build/denoise_experiment [WINDOWS] [DATA_DIR] [RESULTS_DIR] [key=value ...]
//   keys override tto::DenoiseOptions of the NRMF rows: w_pose, w_velocity, w_acceleration,
//   w_smooth, stage1, stage2, ik, lr_scale (the three learning rates times it), lr_rotation, lr_root,
//   init_sigma, w_contact, w_penetration, refine_every, shared_scale, fibre, fibre_every, fibre_grid,
//   squared, w_score, score_sigma_start, score_sigma_end, score_every, score_stride, lr_decay,
//   lr_final (the weight search is done with these); quick=1: the 90-frame windows and the
//   no-prior, full and oracle rows only.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>

#include "experiment_support.hpp"
#include "host/model/backend.hpp"
#include "host/dataset/dataset.hpp"
#include "host/io/text_file.hpp"
#include "host/tto/denoise.hpp"
#include "host/tto/initialise.hpp"
#include "host/tto/smoothing.hpp"

using namespace nrmf;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {

constexpr int J = kCanonicalJoints;

struct Row {
  double mpjpe = 0, acc = 0, skate = 0, seconds = 0, traj_f = 0;
  int n = 0;
  // Rotations (rows that produce a motion): global-rotation error over the joints with a child
  // and over the leaves, per joint, and the output's mean pose-field value.
  double rot = 0, leaf = 0, f = 0;
  int nr = 0;
  std::vector<double> per_joint = std::vector<double>(J, 0.0);
};

struct Protocol {
  std::string md, csv;
};

// The classical priors (rotation Gaussian, window PPCA) without any learned field.
const char* kClassicalRow = "the classical priors alone (rotation + window, no field)";
// The trajectory field and the window Gaussian, each alone, and the default without the former.
const char* kTrajectoryRow = "the trajectory field alone (--priors trajectory)";
const char* kWindowRow = "the window Gaussian alone (--priors window)";
const char* kPerFrameRow = "the per-frame fields alone (--priors pose,velocity,acceleration: the paper's text)";
const char* kNoTrajectoryRow = "NRMF without the trajectory field";
// The window denoiser (the score model), alone and the default without it.
const char* kScoreRow = "the window denoiser alone (--priors score: the score model)";
const char* kNoScoreRow = "NRMF without the window denoiser";
const char* kScoreFilterRow = "the window denoiser's filter alone (no skeleton)";
const std::vector<std::string> kOrder = {"ground truth",
                                         "noisy input",
                                         "gaussian smoothing (best sigma)",
                                         "savitzky-golay (best window and order)",
                                         "the window prior's Wiener filter alone (no skeleton)",
                                         kScoreFilterRow,
                                         "IK to smoothed joints (the initialisation)",
                                         "data + smoothness (no prior)",
                                         "data + smoothness + foot contact (no prior)",
                                         "pose prior only (Stage I: NRDF-like)",
                                         "pose + velocity (T-NRDF-like)",
                                         "pose + acceleration (A-NRDF-like)",
                                         "NRMF without foot contact",
                                         "NRMF + integrator refinement every 40 Stage II iterations",
                                         "NRMF without the rotation prior (the field's fibre projection instead)",
                                         "NRMF with the field's fibre projection after the rotation prior",
                                         "NRMF without the bone-length noise correction",
                                         "NRMF with the canonical rest directions (not fitted to the clip)",
                                         "NRMF without the pose projection in the joints' metric (after Stage II)",
                                         kClassicalRow,
                                         kWindowRow,
                                         kTrajectoryRow,
                                         kScoreRow,
                                         kPerFrameRow,
                                         kNoTrajectoryRow,
                                         kNoScoreRow,
                                         "NRMF without the rotation prior",
                                         "NRMF without the window prior",
                                         "NRMF (pose + velocity + acceleration)",
                                         "NRMF, oracle-coverage model (bound)"};
const char* kOracleRow = "NRMF, oracle-coverage model (bound)";

// One window length: every row on every window, the smoothing widths tuned on these windows.
Protocol run_protocol(const Model& model, const Model* oracle, const std::vector<Trial>& trials, int W, int max_windows,
                      const tto::DenoiseOptions& tuned, bool quick, double noise_m, double noise_euler_deg) {
  const FieldSet fields = cpu_field_set(model), oracle_fields = cpu_field_set(oracle ? *oracle : model);
  const std::vector<std::vector<Vector3d>> gts = experiments::validation_windows(trials, W, max_windows);
  const std::vector<Motion> gms = experiments::validation_motions(trials, W, max_windows);
  auto score_rotations = [&](Row& r, const Motion& pred, size_t w) {
    const std::vector<double> e = experiments::global_rotation_error_deg(pred, gms[w]);
    double inner = 0, leaves = 0;
    int ni = 0;
    for (int j = 0; j < J; ++j) {
      r.per_joint[size_t(j)] += e[size_t(j)];
      if (experiments::has_child(model.skeleton, j))
        inner += e[size_t(j)], ++ni;
      else
        leaves += e[size_t(j)];
    }
    r.rot += inner / ni, r.leaf += leaves / (J - ni), r.f += experiments::mean_pose_f(model, fields, pred), ++r.nr;
  };
  std::map<std::string, Row> rows;
  const std::vector<double> sigmas = {1.0, 1.5, 2.0, 3.0, 4.0};
  const std::vector<std::pair<int, int>> sg = {{2, 2}, {3, 2}, {4, 2}, {5, 2}, {7, 2}, {4, 3}, {5, 3}, {7, 3}, {9, 3}};
  std::vector<Row> smooth(sigmas.size()), sgrows(sg.size());
  auto score = [&](Row& r, const std::vector<Vector3d>& pred, const std::vector<Vector3d>& gt, double sec) {
    r.traj_f += experiments::mean_trajectory_f(model, fields, pred, W);
    r.mpjpe += experiments::mpjpe_mm(pred, gt), r.acc += experiments::acc_error(pred, gt, W, J);
    r.skate += report::foot_skating_mm(pred, W, J), r.seconds += sec, ++r.n;
  };
  double last_full = 0;
  const std::vector<const Trial*> picked = experiments::validation_trials(trials, W, max_windows);
  for (size_t w = 0; w < gts.size(); ++w) {
    std::mt19937_64 rng(1000 + w);
    std::normal_distribution<double> n(0, noise_m > 0 ? noise_m : 1e-300);
    std::vector<Vector3d> y = gts[w];
    if (noise_euler_deg > 0) {
      // RoHM's protocol, as the NRMF authors' released code perturbs: every joint's local rotation
      // (the root's too) times Gaussian Euler angles (z, y, x) of this many degrees, then FK.
      std::normal_distribution<double> e(0, noise_euler_deg * M_PI / 180);
      Motion noisy = gms[w];
      for (auto& q : noisy.local)
        q = so3::canonical_hemisphere(q * so3::exp_quat(Vector3d(0, 0, e(rng))) * so3::exp_quat(Vector3d(0, e(rng), 0)) *
                                      so3::exp_quat(Vector3d(e(rng), 0, 0)));
      y = noisy.joint_positions();
    } else {
      for (auto& p : y) p += Vector3d(n(rng), n(rng), n(rng));
    }
    auto add = [&](const std::string& name, const std::vector<Vector3d>& pred, double sec) { score(rows[name], pred, gts[w], sec); };
    add("ground truth", gts[w], 0);
    score_rotations(rows["ground truth"], gms[w], w);
    add("noisy input", y, 0);
    for (size_t k = 0; k < sigmas.size(); ++k) score(smooth[k], tto::gaussian_smooth(y, W, J, sigmas[k]), gts[w], 0);
    for (size_t k = 0; k < sg.size(); ++k) score(sgrows[k], tto::savitzky_golay(y, W, J, sg[k].first, sg[k].second), gts[w], 0);
    if (!model.window_prior.empty()) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto filtered = tto::window_prior_smooth(model.window_prior, y, W, tto::joint_noise_variance(model.skeleton, y, W));
      add("the window prior's Wiener filter alone (no skeleton)", filtered,
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    if (!model.window_denoiser.empty()) {
      // The same windows and framing through the window denoiser at the measured noise level.
      const auto t0 = std::chrono::steady_clock::now();
      const double sigma = std::sqrt(tto::joint_noise_variance(model.skeleton, y, W));
      const auto filtered = tto::window_denoiser_smooth(model.window_denoiser, model.window_prior, y, W, sigma);
      add(kScoreFilterRow, filtered, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    auto run = [&](const std::string& name, tto::DenoiseOptions o, const Model* with = nullptr) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = with ? tto::denoise(*with, oracle_fields, y, W, o) : tto::denoise(model, fields, y, W, o);
      add(name, r.joints, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (name == "NRMF (pose + velocity + acceleration)") last_full = experiments::mpjpe_mm(r.joints, gts[w]);
      score_rotations(rows[name], r.motion, w);
    };
    tto::DenoiseOptions ds = tuned;
    ds.priors.use = tto::Priors::none();
    run("data + smoothness + foot contact (no prior)", ds);
    run("NRMF (pose + velocity + acceleration)", tuned);
    if (oracle) run(kOracleRow, tuned, oracle);
    std::fprintf(stderr, "%d frames: window %zu/%zu (%s: gaussian sigma 2 %.2f mm, NRMF %.2f mm)\n", W, w + 1, gts.size(),
                 fs::path(picked[w]->file).filename().c_str(), experiments::mpjpe_mm(tto::gaussian_smooth(y, W, J, 2.0), gts[w]),
                 last_full);
    tto::DenoiseOptions window_alone = tuned, trajectory_alone = tuned;
    window_alone.priors.use = tto::parse_priors("window");
    trajectory_alone.priors.use = tto::parse_priors("trajectory");
    run(kWindowRow, window_alone);
    if (!model.trajectory.empty()) {
      run(kTrajectoryRow, trajectory_alone);
      tto::DenoiseOptions no_trajectory = tuned;
      no_trajectory.priors.use = tuned.priors.use.without("trajectory");
      run(kNoTrajectoryRow, no_trajectory);
    }
    if (!model.window_denoiser.empty()) {
      tto::DenoiseOptions score_alone = tuned, no_score = tuned;
      score_alone.priors.use = tto::parse_priors("score");
      no_score.priors.use = tuned.priors.use.without("score");
      run(kScoreRow, score_alone);
      run(kNoScoreRow, no_score);
    }
    if (quick) continue;
    tto::DenoiseOptions per_frame = tuned;
    per_frame.priors.use = tto::parse_priors("pose,velocity,acceleration");
    run(kPerFrameRow, per_frame);
    tto::DenoiseOptions classical = tuned, no_rotation = tuned, no_window = tuned;
    classical.priors.use = tto::parse_priors("rotation,window");
    no_rotation.priors.use = tuned.priors.use.without("rotation");
    no_window.priors.use = tuned.priors.use.without("window");
    run(kClassicalRow, classical);
    run("NRMF without the rotation prior", no_rotation);
    run("NRMF without the window prior", no_window);
    tto::DenoiseOptions ik = tuned;
    ik.priors.use = tto::Priors::none(), ik.stage1_iterations = 0;
    run("IK to smoothed joints (the initialisation)", ik);
    ds.w_contact = ds.w_penetration = 0;
    run("data + smoothness (no prior)", ds);
    tto::DenoiseOptions s1 = tuned;
    experiments::set_ablation(s1.priors, "pose");
    run("pose prior only (Stage I: NRDF-like)", s1);
    tto::DenoiseOptions tv = tuned;
    experiments::set_ablation(tv.priors, "pose,velocity");
    run("pose + velocity (T-NRDF-like)", tv);
    tto::DenoiseOptions ta = tuned;
    experiments::set_ablation(ta.priors, "pose,acceleration");
    run("pose + acceleration (A-NRDF-like)", ta);
    tto::DenoiseOptions nc = tuned;
    nc.w_contact = nc.w_penetration = 0;
    run("NRMF without foot contact", nc);
    tto::DenoiseOptions nf = tuned;
    nf.priors.rotation_fit_iterations = 0, nf.priors.fibre_iterations = 10;
    run("NRMF without the rotation prior (the field's fibre projection instead)", nf);
    nf.priors.rotation_fit_iterations = tuned.priors.rotation_fit_iterations;
    run("NRMF with the field's fibre projection after the rotation prior", nf);
    tto::DenoiseOptions nb = tuned;
    nb.debias_bones = false;
    run("NRMF without the bone-length noise correction", nb);
    tto::DenoiseOptions cr = tuned;
    cr.fit_rest = false;
    run("NRMF with the canonical rest directions (not fitted to the clip)", cr);
    tto::DenoiseOptions ir = tuned;
    ir.refine_every = 40;
    run("NRMF + integrator refinement every 40 Stage II iterations", ir);
    tto::DenoiseOptions np = tuned;
    np.priors.metric.max_iterations = 0;
    run("NRMF without the pose projection in the joints' metric (after Stage II)", np);
  }
  size_t best = 0, best_sg = 0;
  for (size_t k = 1; k < sigmas.size(); ++k)
    if (smooth[k].mpjpe < smooth[best].mpjpe) best = k;
  for (size_t k = 1; k < sg.size(); ++k)
    if (sgrows[k].mpjpe < sgrows[best_sg].mpjpe) best_sg = k;
  rows["gaussian smoothing (best sigma)"] = smooth[best];
  rows["savitzky-golay (best window and order)"] = sgrows[best_sg];
  Protocol out;
  char buf[2048];
  std::snprintf(buf, sizeof buf,
                "## %d-frame windows\n\n%zu windows (the middle %d frames of %s trials that long, dealt round-robin over the "
                "source folders: captures begin and end standing still). Gaussian smoothing: best "
                "of sigma = 1, 1.5, 2, 3, 4 frames (sigma = %.1f); Savitzky-Golay: best of half-windows 2-9 and orders 2-3 "
                "(half-window %d, order %d), both by MPJPE on these windows. Foot skating: mean horizontal displacement (mm "
                "per frame) of ankles and feet in contact (within 5 cm of the clip's lowest foot).\n\n"
                "Rotations: mean geodesic angle between the output's and the truth's global joint rotations over the 17 joints "
                "with a child (their rotation moves a child's position) and over the 5 leaves (head, wrists, feet: the prior alone "
                "sets them), and the output's mean pose-field value.\n\n"
                "| method | MPJPE (mm) | Acc Err (m/s^2) | foot skating (mm/frame) | rot err, 17 joints (deg) | rot err, leaves (deg) | "
                "pose f | trajectory f (mm) | runtime per clip (s) |\n|---|---|---|---|---|---|---|---|---|\n",
                W, gts.size(), W, experiments::held_out_name().c_str(), sigmas[best], sg[best_sg].first, sg[best_sg].second);
  out.md = buf;
  for (const auto& name : kOrder) {
    const Row& r = rows[name];
    if (r.n == 0) continue;
    char rot[128] = "| - | - | -", rot_csv[96] = ",,";
    if (r.nr) {
      std::snprintf(rot, sizeof rot, "| %.1f | %.1f | %.4f", r.rot / r.nr, r.leaf / r.nr, r.f / r.nr);
      std::snprintf(rot_csv, sizeof rot_csv, "%.3f,%.3f,%.5f", r.rot / r.nr, r.leaf / r.nr, r.f / r.nr);
    }
    std::snprintf(buf, sizeof buf, "| %s | %.2f | %.2f | %.2f %s | %.1f | %.3f |\n", name.c_str(), r.mpjpe / r.n, r.acc / r.n,
                  r.skate / r.n, rot, 1000 * r.traj_f / r.n, r.seconds / r.n);
    out.md += buf;
    std::snprintf(buf, sizeof buf, "%d,%s,%.4f,%.4f,%.4f,%s,%.3f,%.4f\n", W, name.c_str(), r.mpjpe / r.n, r.acc / r.n, r.skate / r.n,
                  rot_csv, 1000 * r.traj_f / r.n, r.seconds / r.n);
    out.csv += buf;
  }
  const Row &full = rows["NRMF (pose + velocity + acceleration)"], &g = smooth[best], &sgb = sgrows[best_sg];
  const double best_smooth = std::min(g.mpjpe / g.n, sgb.mpjpe / sgb.n);
  if (rows[kClassicalRow].n > 0) {
    // The share of each part: the three fields on top of the classical priors, and each classical
    // prior on top of everything else.
    auto mm = [&](const char* name) { return rows[name].mpjpe / rows[name].n; };
    const double f = full.mpjpe / full.n;
    std::snprintf(buf, sizeof buf,
                  "\nThe share of each part (MPJPE): the three fields add %.2f mm on top of the classical priors (%.2f mm with "
                  "the rotation and window priors alone, %.2f mm with everything); on top of the rest, the rotation prior adds "
                  "%.2f mm and the window prior %.2f mm.\n",
                  mm(kClassicalRow) - f, mm(kClassicalRow), f, mm("NRMF without the rotation prior") - f,
                  mm("NRMF without the window prior") - f);
    out.md += buf;
  }
  {
    // The floor: against the best smoothing, and against the same optimisation with --priors none.
    const Row& none = rows["data + smoothness + foot contact (no prior)"];
    const double gain = 1 - (full.mpjpe / full.n) / (g.mpjpe / g.n), vs_none = none.mpjpe / none.n - full.mpjpe / full.n;
    std::snprintf(buf, sizeof buf,
                  "\nFull NRMF vs the best-tuned Gaussian smoothing: %.1f %% lower MPJPE (issue 14 floor 20 %%: %s); %.2f mm lower than "
                  "`--priors none` (floor 2 mm: %s); Acc Err %.2f against the smoothing's %.2f (floor: no higher: %s).\n",
                  100 * gain, gain >= 0.20 ? "met" : "missed", vs_none, vs_none >= 2 ? "met" : "missed", full.acc / full.n, g.acc / g.n,
                  full.acc / full.n <= g.acc / g.n ? "met" : "missed");
  }
  out.md += buf;
  // Where the gain comes from: the optimisation without priors, then what the priors add.
  const Row& np = rows["data + smoothness + foot contact (no prior)"];
  std::snprintf(buf, sizeof buf,
                "Of the %.2f mm gained over the best smoothing, the same optimisation without any prior gets %.2f mm "
                "(%.2f mm) and the priors add %.2f mm: the fields sharpen the fit only a little.\n",
                best_smooth - full.mpjpe / full.n, best_smooth - np.mpjpe / np.n, np.mpjpe / np.n, np.mpjpe / np.n - full.mpjpe / full.n);
  out.md += buf;
  if (oracle) {
    const Row& orc = rows[kOracleRow];
    out.md += experiments::oracle_verdict("denoise MPJPE", np.mpjpe / np.n, full.mpjpe / full.n, orc.mpjpe / orc.n, 2.0, "mm");
  }
  std::string best_m = "NRMF (pose + velocity + acceleration)", best_a = best_m;
  for (const auto& name : kOrder) {
    if (name == "ground truth" || name == kOracleRow) continue;
    const Row& r = rows[name];
    if (r.mpjpe / r.n < rows[best_m].mpjpe / rows[best_m].n) best_m = name;
    if (r.acc / r.n < rows[best_a].acc / rows[best_a].n) best_a = name;
  }
  const bool both = best_m == "NRMF (pose + velocity + acceleration)" && best_a == best_m;
  std::snprintf(buf, sizeof buf, "Lowest MPJPE: %s (%.2f mm); lowest Acc Err: %s (%.2f m/s^2); floor (full NRMF best on both): %s.\n\n",
                best_m.c_str(), rows[best_m].mpjpe / rows[best_m].n, best_a.c_str(), rows[best_a].acc / rows[best_a].n,
                both ? "met" : "missed");
  out.md += buf;
  // The rotation floors, against the same optimisation with --priors none.
  const Row &nr = rows["data + smoothness + foot contact (no prior)"], &gt = rows["ground truth"];
  double worst = 0;
  int worst_j = 0;
  std::string per = "| joint | " + std::string("no prior (deg)") + " | NRMF (deg) |\n|---|---|---|\n";
  for (int j = 0; j < J; ++j) {
    const double a = nr.per_joint[size_t(j)] / nr.nr, b = full.per_joint[size_t(j)] / full.nr;
    if (experiments::has_child(model.skeleton, j) && b > worst) worst = b, worst_j = j;
    std::snprintf(buf, sizeof buf, "| %s%s | %.1f | %.1f |\n", model.skeleton.names[size_t(j)].c_str(),
                  experiments::has_child(model.skeleton, j) ? "" : " (leaf)", a, b);
    per += buf;
  }
  const double fr = full.rot / full.nr, nrr = nr.rot / nr.nr, ff = full.f / full.nr, gf = gt.f / gt.nr;
  std::snprintf(buf, sizeof buf,
                "Rotations, full NRMF: %.1f deg over the 17 joints with a child (floor 15: %s), %.2fx the no-prior optimisation's "
                "%.1f deg (floor 0.6x: %s), worst joint %s at %.1f deg (floor 25: %s); leaves %.1f deg; mean pose f %.4f against "
                "%.4f for the clean frames, %.1fx (floor 2x: %s).\n\nPer joint, mean global-rotation error:\n\n",
                fr, fr <= 15 ? "met" : "missed", fr / nrr, nrr, fr <= 0.6 * nrr ? "met" : "missed",
                model.skeleton.names[size_t(worst_j)].c_str(), worst, worst <= 25 ? "met" : "missed", full.leaf / full.nr, ff, gf, ff / gf,
                ff <= 2 * gf ? "met" : "missed");
  out.md += buf + per + "\n";
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const int max_windows = argc > 1 ? std::atoi(argv[1]) : 24;
  const std::string data = experiments::data_dir_arg(argc, argv, 2);
  const std::string out_dir = experiments::arg_or(argc, argv, 3, "results/denoise");
  tto::DenoiseOptions tuned;
  auto& o = tuned;
  double noise_m = 0.04;       // noise_m=0: the clean joints, what the skeleton itself can represent
  double noise_euler_deg = 0;  // noise_euler_deg=5: RoHM's rotation noise in place of noise_m
  bool quick = false;          // quick=1: 90-frame windows, only the no-prior, full and oracle rows (for searches)
  if (!experiments::apply_overrides(
          argc, argv, 4, "denoise_experiment",
          {{"w_pose", [&](double x) { o.priors.weights.pose = x; }},
           {"normalise_body_scale", [&](double x) { o.normalise_body_scale = x != 0; }},
           {"training_body", [&](double x) { o.priors.training_body = x != 0; }},
           {"w_velocity", [&](double x) { o.priors.weights.velocity = x; }},
           {"w_acceleration", [&](double x) { o.priors.weights.acceleration = x; }},
           {"w_smooth", [&](double x) { o.w_smooth = x; }},
           {"stage1", [&](double x) { o.stage1_iterations = int(x); }},
           {"stage2", [&](double x) { o.stage2_iterations = int(x); }},
           {"ik", [&](double x) { o.ik_iterations = int(x); }},
           {"lr_scale", [&](double x) { o.lr_rotation *= x, o.lr_root *= x, o.lr_bone *= x; }},
           {"lr_rotation", [&](double x) { o.lr_rotation = x; }},
           {"lr_root", [&](double x) { o.lr_root = x; }},
           {"init_sigma", [&](double x) { o.init_sigma = x; }},
           {"w_contact", [&](double x) { o.w_contact = x; }},
           {"w_penetration", [&](double x) { o.w_penetration = x; }},
           {"refine_every", [&](double x) { o.refine_every = int(x); }},
           {"metric", [&](double x) { o.priors.metric.max_iterations = int(x); }},
           {"metric_cost", [&](double x) { o.priors.metric.rotation_cost = x; }},
           {"metric_sigma", [&](double x) { o.priors.metric.temporal_sigma = x; }},
           {"metric_tolerance", [&](double x) { o.priors.metric.tolerance = x; }},
           {"metric_eta", [&](double x) { o.priors.metric.eta = x; }},
           {"metric_angle", [&](double x) { o.priors.metric.max_angle = x; }},
           {"metric_growth", [&](double x) { o.priors.metric.max_cost_growth = x; }},
           {"metric_backtracks", [&](double x) { o.priors.metric.backtracks = int(x); }},
           {"shared_scale", [&](double x) { o.shared_scale = x; }},
           {"lr_decay", [&](double x) { o.lr_decay = x; }},
           {"lr_final", [&](double x) { o.lr_final = x; }},
           {"fibre", [&](double x) { o.priors.fibre_iterations = int(x); }},
           {"fibre_every", [&](double x) { o.priors.fibre_every = int(x); }},
           {"fibre_grid", [&](double x) { o.priors.fibre_grid = int(x); }},
           {"rotation_prior", [&](double x) { o.priors.rotation_fit_iterations = int(x); }},
           {"rotation_smoothing", [&](double x) { o.priors.rotation_smoothing = x; }},
           {"w_rotation_prior", [&](double x) { o.priors.weights.rotation = x; }},
           {"w_window", [&](double x) { o.priors.weights.window = x; }},
           {"window_stride", [&](double x) { o.priors.window_stride = int(x); }},
           {"window_init", [&](double x) { o.window_init = x != 0; }},
           {"w_trajectory", [&](double x) { o.priors.weights.trajectory = x; }},
           {"trajectory_anneal", [&](double x) { o.priors.trajectory_anneal = x; }},
           {"trajectory_stride", [&](double x) { o.priors.trajectory_stride = int(x); }},
           {"trajectory_reframe", [&](double x) { o.priors.trajectory_reframe = int(x); }},
           {"w_score", [&](double x) { o.priors.weights.score = x; }},
           {"score_sigma_start", [&](double x) { o.priors.score_sigma_start = x; }},
           {"score_sigma_end", [&](double x) { o.priors.score_sigma_end = x; }},
           {"score_every", [&](double x) { o.priors.score_every = int(x); }},
           {"score_stride", [&](double x) { o.priors.score_stride = int(x); }},
           {"debias_bones", [&](double x) { o.debias_bones = x != 0; }},
           {"squared", [&](double x) { o.priors.penalty = x != 0 ? tto::PriorPenalty::Squared : tto::PriorPenalty::Linear; }},
           {"noise_m", [&](double x) { noise_m = x; }},
           {"noise_euler_deg", [&](double x) { noise_euler_deg = x; }},
           {"fit_rest", [&](double x) { o.fit_rest = x != 0; }},
           {"quick", [&](double x) { quick = x != 0; }}}))
    return 2;
  try {
    const Model model = load_model(experiments::model_path());
    Model oracle_model;
    const bool have_oracle = experiments::load_oracle_model(oracle_model);
    const auto trials = experiments::evaluation_trials(data);
    char smoothing[32];
    std::snprintf(smoothing, sizeof smoothing, "%.1f", tuned.priors.rotation_smoothing);
    std::string md =
        "# Denoising (" + experiments::split_label() + ")\n\nCommand: `build/denoise_experiment " + std::to_string(max_windows) +
        experiments::split_args() + (noise_euler_deg > 0 ? " noise_euler_deg=" + std::to_string(noise_euler_deg) : std::string()) +
        (noise_euler_deg > 0 ? "`. Protocol: every joint's local rotation (the root's too) times Gaussian Euler angles (z, y, x) of " +
                                   std::to_string(noise_euler_deg) + " degrees (RoHM's, as the NRMF authors' released code perturbs)"
                             : std::string("`. Protocol: N(0, 4 cm) i.i.d. on every coordinate of the 22 joints")) +
        ", metrics in global coordinates. "
        "NRMF options (every prior row): w_pose " +
        std::to_string(tuned.priors.weights.pose) + ", w_velocity " + std::to_string(tuned.priors.weights.velocity) + ", w_acceleration " +
        std::to_string(tuned.priors.weights.acceleration) + ", w_smooth " + std::to_string(tuned.w_smooth) + ", w_contact " +
        std::to_string(tuned.w_contact) + ", w_penetration " + std::to_string(tuned.w_penetration) + ", Adam shared_scale " +
        std::to_string(tuned.shared_scale) + ", init_sigma " + std::to_string(tuned.init_sigma) +
        ", the model's rotation prior (all joints together) fitted in the fibre over the clip after the initialisation (up to " +
        std::to_string(tuned.priors.rotation_fit_iterations) + " Levenberg-Marquardt steps, smoothness " + smoothing +
        " rad/s; the rows that use the field's fibre projection give it 10 iterations after a " + std::to_string(tuned.priors.fibre_grid) +
        "-angle search), rest directions of the pelvis's and spine3's children fitted to the clip (fit_rest_directions), iterations " +
        std::to_string(tuned.stage1_iterations) + " + " + std::to_string(tuned.stage2_iterations) +
        "; T-NRDF-like and A-NRDF-like rows set the other weight to 0; every row from Stage I on has the foot-contact and "
        "floor terms unless it says otherwise." +
        (have_oracle ? std::string(" Oracle-coverage row: the same options with the model of `") + experiments::kOracleCommand +
                           "`; its pose f is scored by the shipped model."
                     : std::string()) +
        "\n\n";
    std::string csv = "frames,method,mpjpe_mm,acc_err,foot_skating_mm,rot_err_deg,leaf_rot_err_deg,pose_f,trajectory_f_mm,seconds\n";
    for (int W : {90, 60}) {
      if (quick && W != 90) continue;
      const Protocol p =
          run_protocol(model, have_oracle ? &oracle_model : nullptr, trials, W, max_windows, tuned, quick, noise_m, noise_euler_deg);
      md += p.md;
      csv += p.csv;
    }
    fs::create_directories(out_dir);
    md += experiments::tuning_note("denoise");
    io::write_file_atomic(out_dir + "/summary.md", md);
    io::write_file_atomic(out_dir + "/metrics.csv", csv);
    io::write_file_atomic(
        out_dir + "/config.json",
        nlohmann::json(
            {{"windows", max_windows}, {"frames", {90, 60}}, {"noise_m", noise_m}, {"noise_euler_deg", noise_euler_deg}, {"data", data}})
                .dump(2) +
            "\n");
    std::fputs(md.c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "denoise_experiment: error: %s\n", e.what());
    return 1;
  }
}
