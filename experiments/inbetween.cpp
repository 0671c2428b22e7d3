// Experiment: in-betweening (LaFAN1-style protocol on our validation split): per window
// 10 context frames, a gap of G frames, one target frame after it; G in {5, 15, 30, 45}. L2P:
// mean over gap frames of the L2 norm of the stacked global joint positions' error (m); L2Q: the
// same for stacked global quaternions (each aligned to the ground truth's hemisphere). Rows:
// zero-velocity (hold), SLERP/LERP, the same refinement with the smoothness term only (the
// priors' ablation), NRMF (SLERP refined by the priors: the three fields and motion matching on
// the model's motion library), and each of those two alone. NPSS (normalised power
// spectrum similarity, lower is better): per global-quaternion component over the gap frames, the
// earth mover's distance between the normalised power spectra of prediction and ground truth,
// weighted by the ground truth's power.
// Usage: build/inbetween_experiment [WINDOWS] [DATA_DIR] [RESULTS_DIR] [key=value ...]
//   keys override tto::InbetweenOptions: w_pose, w_velocity, w_acceleration, w_smooth, iterations,
//   lr_rotation, lr_root, shared_scale, w_window, window_stride, window_reframe, context, library_k,
//   w_library, library_tension, library_spread (the weight search is done with these).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "experiment_support.hpp"
#include "host/model/backend.hpp"
#include "host/dataset/dataset.hpp"
#include "host/io/text_file.hpp"
#include "host/tto/inbetween.hpp"

using namespace nrmf;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {

struct Score {
  double traj_f = 0;  // the trajectory field's mean distance over the windows, metres
  double l2p = 0, l2q = 0, npss = 0, seconds = 0;
  int n = 0;
};

// NPSS over sequences x[t][f] (t: gap frames, f: features), DFT power spectra per feature.
double npss(const std::vector<std::vector<double>>& gt, const std::vector<std::vector<double>>& pred) {
  const size_t T = gt.size(), F = gt[0].size();
  auto power = [&](const std::vector<std::vector<double>>& x, size_t f) {
    std::vector<double> p(T / 2 + 1, 0.0);
    for (size_t k = 0; k < p.size(); ++k) {
      double re = 0, im = 0;
      for (size_t t = 0; t < T; ++t) {
        const double a = -2 * M_PI * double(k * t) / double(T);
        re += x[t][f] * std::cos(a), im += x[t][f] * std::sin(a);
      }
      p[k] = re * re + im * im;
    }
    return p;
  };
  double total = 0, weighted = 0;
  for (size_t f = 0; f < F; ++f) {
    auto pg = power(gt, f), pp = power(pred, f);
    double sg = 0, sp = 0;
    for (size_t k = 0; k < pg.size(); ++k) sg += pg[k], sp += pp[k];
    if (sg <= 0) continue;
    double cg = 0, cp = 0, emd = 0;
    for (size_t k = 0; k < pg.size(); ++k) {
      cg += pg[k] / sg, cp += sp > 0 ? pp[k] / sp : 0.0;
      emd += std::abs(cg - cp);
    }
    weighted += emd * sg, total += sg;
  }
  return total > 0 ? weighted / total : 0.0;
}

void score(const Motion& pred, const Motion& gt, int start, int end, double seconds, Score& s) {
  const int J = gt.joints();
  const auto P = pred.joint_positions(), G = gt.joint_positions();
  std::vector<Quatd> qp(size_t(gt.frames) * J), qg(size_t(gt.frames) * J);
  std::vector<Vector3d> tmp(size_t(gt.frames) * J);
  forward_kinematics(pred.skeleton, pred.frames, pred.root.data(), pred.local.data(), tmp.data(), qp.data());
  forward_kinematics(gt.skeleton, gt.frames, gt.root.data(), gt.local.data(), tmp.data(), qg.data());
  double l2p = 0, l2q = 0;
  std::vector<std::vector<double>> fg, fp;
  for (int t = start; t < end; ++t) {
    std::vector<double> a4, b4;
    for (int j = 0; j < J; ++j) {
      Quatd a = qp[size_t(t) * J + j];
      const Quatd& b = qg[size_t(t) * J + j];
      if (a.dot(b) < 0) a = a.negated();
      a4.insert(a4.end(), {a.w, a.x, a.y, a.z});
      b4.insert(b4.end(), {b.w, b.x, b.y, b.z});
    }
    fp.push_back(a4), fg.push_back(b4);
  }
  for (int t = start; t < end; ++t) {
    double ep = 0, eq = 0;
    for (int j = 0; j < J; ++j) {
      ep += (P[size_t(t) * J + j] - G[size_t(t) * J + j]).squaredNorm();
      Quatd a = qp[size_t(t) * J + j];
      const Quatd& b = qg[size_t(t) * J + j];
      if (a.dot(b) < 0) a = a.negated();
      eq += (a.w - b.w) * (a.w - b.w) + (a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z);
    }
    l2p += std::sqrt(ep), l2q += std::sqrt(eq);
  }
  s.l2p += l2p / (end - start), s.l2q += l2q / (end - start), s.npss += npss(fg, fp), s.seconds += seconds, ++s.n;
}

}  // namespace

int main(int argc, char** argv) {
  const int max_windows = argc > 1 ? std::atoi(argv[1]) : 24;
  const std::string data = experiments::data_dir_arg(argc, argv, 2);
  const std::string out_dir = experiments::arg_or(argc, argv, 3, "results/inbetween");
  tto::InbetweenOptions tuned;
  auto& o = tuned;
  if (!experiments::apply_overrides(argc, argv, 4, "inbetween_experiment",
                                    {{"w_pose", [&](double x) { o.priors.weights.pose = x; }},
                                     {"w_velocity", [&](double x) { o.priors.weights.velocity = x; }},
                                     {"w_acceleration", [&](double x) { o.priors.weights.acceleration = x; }},
                                     {"w_smooth", [&](double x) { o.w_smooth = x; }},
                                     {"iterations", [&](double x) { o.iterations = int(x); }},
                                     {"lr_rotation", [&](double x) { o.lr_rotation = x; }},
                                     {"lr_root", [&](double x) { o.lr_root = x; }},
                                     {"shared_scale", [&](double x) { o.shared_scale = x; }},
                                     {"w_window", [&](double x) { o.priors.weights.window = x; }},
                                     {"window_stride", [&](double x) { o.priors.window_stride = int(x); }},
                                     {"window_reframe", [&](double x) { o.priors.window_reframe = int(x); }},
                                     {"context", [&](double x) { o.context = int(x); }},
                                     {"library_k", [&](double x) { o.priors.library_k = int(x); }},
                                     {"w_library", [&](double x) { o.priors.weights.library = x; }},
                                     {"library_tension", [&](double x) { o.priors.library_tension = x; }},
                                     {"library_spread", [&](double x) { o.priors.library_spread = x; }},
                                     {"library_reach", [&](double x) { o.priors.library_reach = x; }},
                                     {"w_trajectory", [&](double x) { o.priors.weights.trajectory = x; }},
                                     {"trajectory_anneal", [&](double x) { o.priors.trajectory_anneal = x; }},
                                     {"trajectory_stride", [&](double x) { o.priors.trajectory_stride = int(x); }},
                                     {"trajectory_reframe", [&](double x) { o.priors.trajectory_reframe = int(x); }},
                                     {"w_score", [&](double x) { o.priors.weights.score = x; }},
                                     {"training_body", [&](double x) { o.priors.training_body = x != 0; }},
                                     {"score_sigma_start", [&](double x) { o.priors.score_sigma_start = x; }},
                                     {"score_sigma_end", [&](double x) { o.priors.score_sigma_end = x; }}}))
    return 2;
  try {
    const Model model = load_model(experiments::model_path());
    const FieldSet fields = cpu_field_set(model);
    const auto trials = experiments::evaluation_trials(data);
    std::vector<const Motion*> clips;
    std::vector<std::string> sources;  // each clip's folder
    auto source_of = [](const Trial& t) { return std::filesystem::path(t.file).parent_path().string(); };
    for (const Trial* t : experiments::validation_trials(trials, 65, max_windows))
      clips.push_back(&t->imported.motion), sources.push_back(source_of(*t));
    const int gaps[] = {5, 15, 30, 45};
    const char* names[] = {"zero-velocity",
                           "SLERP / LERP",
                           "smoothness only (no prior)",
                           "NRMF (the three fields + the model's motion library)",
                           "integrator rollout blended into SLERP (no optimisation)",
                           "NRMF from the integrator rollout",
                           "the three fields with the oracle-coverage model (bound)",
                           "smoothness + the motion library (no learned field)",
                           "the three fields without the motion library",
                           "NRMF with the other datasets' training trials as the library (motion from elsewhere)",
                           "the trajectory field alone (--priors trajectory)",
                           "the trajectory field + the motion library (--priors trajectory,library)",
                           "the window denoiser alone (--priors score: the score model)",
                           "the window denoiser + the motion library (--priors score,library)"};
    constexpr int kMethods = 14;
    Model oracle_model;
    const bool have_oracle = experiments::load_oracle_model(oracle_model);
    if (!model.motion_library) throw Error("the shipped model has no motion library (build/add_motion_library models/nrmf.h5)");
    // The last row's libraries leave out the clip's own folder (dataset): how motion matching does
    // on motion no library trial shares a source with. Never a validation trial.
    std::map<std::string, std::unique_ptr<MotionLibrary>> elsewhere;
    for (const std::string& s : std::set<std::string>(sources.begin(), sources.end())) {
      MotionClips others;
      for (const auto& t : trials)
        if (t.part == Part::Train && source_of(t) != s) others.push_back(t.imported.motion.joint_positions());
      elsewhere.emplace(s, std::make_unique<MotionLibrary>(std::move(others)));
    }
    tto::InbetweenOptions library_only = tuned, fields_only = tuned, oracle_fields_only = tuned;
    library_only.priors.use = tto::Priors::none().with("library");
    fields_only.priors.use = oracle_fields_only.priors.use = tto::Priors().without("library");
    tto::InbetweenOptions from_rollout = fields_only;
    from_rollout.rollout_start = true;
    const FieldSet oracle_fields = cpu_field_set(have_oracle ? oracle_model : model);
    tto::InbetweenOptions trajectory_only = tuned, trajectory_library = tuned;
    trajectory_only.priors.use = tto::parse_priors("trajectory");
    trajectory_library.priors.use = tto::parse_priors("trajectory,library");
    experiments::weigh_trajectory(trajectory_only.priors);
    experiments::weigh_trajectory(trajectory_library.priors);
    tto::InbetweenOptions score_only = tuned, score_library = tuned;
    score_only.priors.use = tto::parse_priors("score");
    score_library.priors.use = tto::parse_priors("score,library");
    for (auto* o : {&score_only, &score_library})
      if (o->priors.weights.score <= 0) o->priors.weights.score = tto::PriorWeights().score;
    tto::InbetweenOptions no_prior = tuned;
    no_prior.priors.use = tto::Priors::none();
    std::string md =
        "# In-betweening (" + experiments::split_label() + ")\n\nCommand: `build/inbetween_experiment " + std::to_string(max_windows) +
        experiments::split_args() + "`. " + std::to_string(clips.size()) + " windows (the middle frames of " +
        experiments::held_out_name() +
        " trials with at least 65 frames, dealt round-robin over the source folders): 10 context "
        "frames, the "
        "gap, one target frame. L2P in metres (stacked 22 x 3 global positions), L2Q on stacked global "
        "quaternions; both averaged over the gap frames, then over windows. NPSS on the global quaternion "
        "components over the gap (per window, then averaged; lower is better). NRMF options: the defaults of "
        "`tto::InbetweenOptions`; the motion library is the model's `/motion_library` (every training trial's "
        "joints, never a validation one; `build/add_motion_library`)." +
        (have_oracle ? std::string(" Oracle-coverage rows: the same options with the model of `") + experiments::kOracleCommand + "`."
                     : std::string()) +
        "\n\n"
        "| gap | method | L2P | L2Q | NPSS | trajectory f (mm) | runtime per clip (s) |\n|---|---|---|---|---|---|---|\n";
    std::string csv = "gap,method,l2p,l2q,npss,seconds\n", floors;
    for (int G : gaps) {
      Score s[kMethods];
      double truth_f = 0;
      for (size_t c = 0; c < clips.size(); ++c) {
        const Motion* full = clips[c];
        const Motion gt = experiments::middle_window(*full, 10 + G + 1);
        truth_f += experiments::mean_trajectory_f(model, fields, gt.joint_positions(), gt.frames) / double(clips.size());
        tto::InbetweenOptions matched_elsewhere = tuned;
        matched_elsewhere.priors.library = elsewhere.at(sources[c]).get();
        const int start = 10, end = 10 + G;
        for (int k = 0; k < kMethods; ++k) {
          if ((k == 6 && !have_oracle) || ((k == 10 || k == 11) && model.trajectory.empty()) || (k >= 12 && model.window_denoiser.empty()))
            continue;
          const auto t0 = std::chrono::steady_clock::now();
          const Motion pred =
              k == 0   ? tto::hold_inbetween(gt, start, end)
              : k == 1 ? tto::slerp_inbetween(gt, start, end)
              : k == 4 ? tto::rollout_inbetween(fields, gt, start, end)
                       : tto::nrmf_inbetween(k == 6 && have_oracle ? oracle_model : model, k == 6 ? oracle_fields : fields, gt, start, end,
                                             k == 2    ? no_prior
                                             : k == 5  ? from_rollout
                                             : k == 6  ? oracle_fields_only
                                             : k == 7  ? library_only
                                             : k == 8  ? fields_only
                                             : k == 9  ? matched_elsewhere
                                             : k == 10 ? trajectory_only
                                             : k == 11 ? trajectory_library
                                             : k == 12 ? score_only
                                             : k == 13 ? score_library
                                                       : tuned)
                             .motion;
          score(pred, gt, start, end, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), s[k]);
          s[k].traj_f += experiments::mean_trajectory_f(model, fields, pred.joint_positions(), pred.frames);
        }
      }
      for (int k = 0; k < kMethods; ++k) {
        if (s[k].n == 0) continue;
        char line[256];
        std::snprintf(line, sizeof line, "| %d | %s | %.4f | %.4f | %.4f | %.1f | %.3f |\n", G, names[k], s[k].l2p / s[k].n,
                      s[k].l2q / s[k].n, s[k].npss / s[k].n, 1000 * s[k].traj_f / s[k].n, s[k].seconds / s[k].n);
        md += line;
        std::snprintf(line, sizeof line, "%d,%s,%.6f,%.6f,%.6f,%.4f\n", G, names[k], s[k].l2p / s[k].n, s[k].l2q / s[k].n,
                      s[k].npss / s[k].n, s[k].seconds / s[k].n);
        csv += line;
      }
      auto mean = [&](int k, double Score::*f) { return s[k].*f / s[k].n; };
      if (!model.trajectory.empty()) {
        char line[640];
        std::snprintf(line, sizeof line, "* gap %d: the trajectory field's mean distance over the true windows, %.1f mm\n", G,
                      1000 * truth_f);
        floors += line;
        if (G >= 30) {
          const double alone = mean(10, &Score::l2p) / mean(1, &Score::l2p), with = 1 - mean(11, &Score::l2p) / mean(7, &Score::l2p);
          const bool npss = mean(10, &Score::npss) < mean(1, &Score::npss);
          std::snprintf(line, sizeof line,
                        "* gap %d, the trajectory field's floors: alone L2P %.2fx SLERP's (floor 0.80x: %s), NPSS %.4f against %.4f "
                        "(floor below: %s); with the library %.1f %% below the library alone (floor 5 %%: %s)\n",
                        G, alone, alone <= 0.8 ? "met" : "missed", mean(10, &Score::npss), mean(1, &Score::npss), npss ? "met" : "missed",
                        100 * with, with >= 0.05 ? "met" : "missed");
          floors += line;
        }
      }
      char line[512];
      if (G >= 30) {
        const bool l2p = mean(3, &Score::l2p) < mean(1, &Score::l2p), np = mean(3, &Score::npss) < mean(1, &Score::npss);
        std::snprintf(line, sizeof line,
                      "* gap %d, NRMF vs SLERP (issue 5 floor, and issue 14 for NPSS: better on both): L2P %.4f vs %.4f (%s), NPSS %.4f vs "
                      "%.4f (%s)\n",
                      G, mean(3, &Score::l2p), mean(1, &Score::l2p), l2p ? "met" : "missed", mean(3, &Score::npss), mean(1, &Score::npss),
                      np ? "met" : "missed");
        floors += line;
      }
      if (G == 30) {
        // The floor at gap 30: the priors must carry L2P.
        const double vs_slerp = 1 - mean(3, &Score::l2p) / mean(1, &Score::l2p), vs_none = 1 - mean(3, &Score::l2p) / mean(2, &Score::l2p);
        std::snprintf(
            line, sizeof line,
            "* gap 30, issue 14 floor: L2P %.1f %% below SLERP (floor 10 %%: %s) and %.1f %% below `--priors none` (floor 3 %%: %s)\n",
            100 * vs_slerp, vs_slerp >= 0.10 ? "met" : "missed", 100 * vs_none, vs_none >= 0.03 ? "met" : "missed");
        floors += line;
        if (have_oracle)
          floors += "* gap 30, the three fields alone: " + experiments::oracle_verdict("in-betweening L2P", mean(2, &Score::l2p),
                                                                                       mean(8, &Score::l2p), mean(6, &Score::l2p),
                                                                                       0.03 * mean(2, &Score::l2p), "m");
      }
      std::snprintf(
          line, sizeof line,
          "* gap %d, the motion library's share: NRMF %.4f, without the library %.4f, the library without the fields %.4f; "
          "with only other datasets' trials as the library %.4f (%.1f %% below SLERP, %+.1f %% against the fields without a library)\n",
          G, mean(3, &Score::l2p), mean(8, &Score::l2p), mean(7, &Score::l2p), mean(9, &Score::l2p),
          100 * (1 - mean(9, &Score::l2p) / mean(1, &Score::l2p)), 100 * (mean(9, &Score::l2p) / mean(8, &Score::l2p) - 1));
      floors += line;
      std::snprintf(line, sizeof line,
                    "* gap %d, the three fields starting from the integrator rollout instead of SLERP (issue 14 item 5): L2P %+.4f, L2Q "
                    "%+.4f, NPSS %+.4f\n",
                    G, mean(5, &Score::l2p) - mean(8, &Score::l2p), mean(5, &Score::l2q) - mean(8, &Score::l2q),
                    mean(5, &Score::npss) - mean(8, &Score::npss));
      floors += line;
      std::snprintf(
          line, sizeof line,
          "* gap %d, what the priors add (NRMF minus smoothness only): L2P %+.4f, L2Q %+.4f, NPSS %+.4f; the three fields on top of "
          "the library (NRMF minus the library alone): L2P %+.4f\n",
          G, mean(3, &Score::l2p) - mean(2, &Score::l2p), mean(3, &Score::l2q) - mean(2, &Score::l2q),
          mean(3, &Score::npss) - mean(2, &Score::npss), mean(3, &Score::l2p) - mean(7, &Score::l2p));
      floors += line;
      std::fprintf(stderr, "gap %d done\n", G);
    }
    md += "\n" + floors;
    fs::create_directories(out_dir);
    md += experiments::tuning_note("inbetween");
    io::write_file_atomic(out_dir + "/summary.md", md);
    io::write_file_atomic(out_dir + "/metrics.csv", csv);
    io::write_file_atomic(
        out_dir + "/config.json",
        nlohmann::json({{"windows", clips.size()}, {"context", 10}, {"gaps", {5, 15, 30, 45}}, {"data", data}}).dump(2) + "\n");
    std::fputs(md.c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "inbetween_experiment: error: %s\n", e.what());
    return 1;
  }
}
