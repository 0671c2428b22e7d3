// Experiment: denoising from partial observations (HuMoR's occlusion protocol on our
// validation split): 90-frame windows, N(0, 4 cm) on the seen joints, and either every joint lower
// than 0.9 m hidden (per frame, from the ground truth; Y up, floor at 0) or the lower body hidden
// throughout; MPJPE on the hidden joints, the seen joints and all, and Acc Err.
// Usage: build/partial_experiment [WINDOWS] [DATA_DIR] [RESULTS_DIR]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <set>

#include "experiment_support.hpp"
#include "host/model/backend.hpp"
#include "host/dataset/dataset.hpp"
#include "host/io/text_file.hpp"
#include "host/tto/denoise.hpp"

using namespace nrmf;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {

constexpr int J = kCanonicalJoints, W = 90;

struct Row {
  double hidden = 0, seen = 0, all = 0, acc = 0, seconds = 0;
  int n = 0;
};

// Mean error (mm) over the joints whose visibility equals `want`.
double masked_mpjpe_mm(const std::vector<Vector3d>& a, const std::vector<Vector3d>& b, const std::vector<double>& vis, bool want) {
  double s = 0;
  long n = 0;
  for (size_t i = 0; i < a.size(); ++i)
    if ((vis[i] > 0) == want) s += (a[i] - b[i]).norm(), ++n;
  return n ? 1000 * s / double(n) : 0.0;
}

const std::vector<std::string> kRows = {"data + smoothness (no prior)",
                                        "pose prior only (Stage I)",
                                        "NRMF (pose + velocity + acceleration)",
                                        "NRMF with the trajectory field (off by default where joints are hidden)",
                                        "the trajectory field alone (--priors trajectory)",
                                        "the window Gaussian alone (--priors window)",
                                        "NRMF, the hidden joints first filled by Langevin sampling of the trajectory field",
                                        "the window denoiser alone (--priors score: the score model)",
                                        "NRMF without the window denoiser",
                                        "NRMF without the window denoiser's in-filling of the hidden joints (the score prior kept)"};

}  // namespace

int main(int argc, char** argv) {
  const int max_windows = argc > 1 ? std::atoi(argv[1]) : 24;
  const std::string data = experiments::data_dir_arg(argc, argv, 2);
  const std::string out_dir = experiments::arg_or(argc, argv, 3, "results/partial");
  tto::ScoreFillOptions fill = tto::DenoiseOptions().score_fill;  // the hidden joints' in-filling, fill_...=... to sweep it
  std::set<int> only;                                             // rows=I,J,...: the rows run, by their index in kRows (all when unset)
  std::vector<char*> args(argv, argv + argc);
  for (auto it = args.begin() + std::min(argc, 4); it != args.end();)
    if (std::string(*it).rfind("rows=", 0) == 0)
      only = experiments::index_list(*it + 5), it = args.erase(it);
    else
      ++it;
  if (!experiments::apply_overrides(int(args.size()), args.data(), 4, "partial_experiment",
                                    {{"fill_levels", [&](double v) { fill.levels = int(v); }},
                                     {"fill_start", [&](double v) { fill.sigma_start = v; }},
                                     {"fill_end", [&](double v) { fill.sigma_end = v; }},
                                     {"fill_renoise", [&](double v) { fill.renoise = v; }},
                                     {"fill_steps", [&](double v) { fill.steps = int(v); }},
                                     {"fill_stride", [&](double v) { fill.stride = int(v); }}}))
    return 2;
  try {
    const Model model = load_model(experiments::model_path());
    const FieldSet fields = cpu_field_set(model);
    const auto trials = experiments::evaluation_trials(data);
    const auto gts = experiments::validation_windows(trials, W, max_windows);
    const int lower_body[] = {1, 2, 4, 5, 7, 8, 10, 11};  // hips, knees, ankles, feet (SMPL-22)
    std::string md = "# Denoising from partial observations (" + experiments::split_label() + ")\n\nCommand: `build/partial_experiment " +
                     std::to_string(max_windows) + experiments::split_args() + "`. " + std::to_string(gts.size()) +
                     " windows of 90 frames (the middle 90 frames of " + experiments::held_out_name() +
                     " trials, dealt round-robin over the source folders), N(0, 4 "
                     "cm) i.i.d. on every coordinate of the "
                     "seen joints; hidden joints are given to the optimisation as unknown (weight 0) and come from the skeleton, the "
                     "smoothness term and the priors. Options: the defaults of `tto::DenoiseOptions` (`nrmf denoise`).\n\n";
    std::string csv = "mask,method,mpjpe_hidden_mm,mpjpe_seen_mm,mpjpe_all_mm,acc_err,seconds\n";
    for (const std::string mask : {"below 0.9 m", "lower body"}) {
      std::map<std::string, Row> rows;
      double hidden_share = 0;
      for (size_t w = 0; w < gts.size(); ++w) {
        std::vector<double> vis(gts[w].size(), 1.0);
        for (int t = 0; t < W; ++t)
          for (int j = 0; j < J; ++j) {
            const size_t k = size_t(t) * J + j;
            if (mask == "below 0.9 m" && gts[w][k].y() < 0.9) vis[k] = 0;
          }
        if (mask == "lower body")
          for (int t = 0; t < W; ++t)
            for (int j : lower_body) vis[size_t(t) * J + j] = 0;
        std::mt19937_64 rng(2000 + w);
        std::normal_distribution<double> n(0, 0.04);
        std::vector<Vector3d> y = gts[w];
        for (size_t k = 0; k < y.size(); ++k) {
          y[k] += Vector3d(n(rng), n(rng), n(rng));
          if (vis[k] <= 0) y[k].setConstant(std::nan(""));  // what a caller without the joint would pass
          hidden_share += (vis[k] <= 0) / double(y.size() * gts.size());
        }
        for (const auto& name : kRows) {
          if ((name == kRows[3] || name == kRows[4] || name == kRows[6]) && model.trajectory.empty()) continue;
          if ((name == kRows[7] || name == kRows[8] || name == kRows[9]) && model.window_denoiser.empty()) continue;
          if (!only.empty() && !only.count(int(&name - &kRows[0]))) continue;
          tto::DenoiseOptions o;
          o.visibility = vis;
          if (name == kRows[0]) o.priors.use = tto::Priors::none();
          if (name == kRows[1]) experiments::set_ablation(o.priors, "pose");
          if (name == kRows[3]) o.trajectory_when_hidden = true;
          if (name == kRows[4]) o.priors.use = tto::parse_priors("trajectory");
          if (name == kRows[5]) o.priors.use = tto::parse_priors("window");
          if (name == kRows[6]) o.fill_hidden = o.trajectory_when_hidden = true;
          if (name == kRows[4]) o.trajectory_when_hidden = true;
          if (name == kRows[7]) o.priors.use = tto::parse_priors("score");
          if (name == kRows[8]) o.priors.use = o.priors.use.without("score");
          if (name == kRows[9]) o.score_fill_hidden = false;
          o.score_fill = fill;
          const auto t0 = std::chrono::steady_clock::now();
          const auto r = tto::denoise(model, fields, y, W, o);
          Row& row = rows[name];
          row.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          row.hidden += masked_mpjpe_mm(r.joints, gts[w], vis, false), row.seen += masked_mpjpe_mm(r.joints, gts[w], vis, true);
          row.all += experiments::mpjpe_mm(r.joints, gts[w]), row.acc += experiments::acc_error(r.joints, gts[w], W, J), ++row.n;
        }
        std::fprintf(stderr, "%s: window %zu/%zu done\n", mask.c_str(), w + 1, gts.size());
      }
      char buf[1024];
      std::snprintf(
          buf, sizeof buf,
          "## %s hidden\n\n%.1f %% of the joint observations hidden.\n\n| method | MPJPE hidden (mm) | MPJPE seen (mm) | MPJPE all (mm) "
          "| Acc Err (m/s^2) | runtime per clip (s) |\n|---|---|---|---|---|---|\n",
          mask.c_str(), 100 * hidden_share);
      md += buf;
      for (const auto& name : kRows) {
        const Row& r = rows[name];
        if (r.n == 0) continue;
        std::snprintf(buf, sizeof buf, "| %s | %.2f | %.2f | %.2f | %.2f | %.3f |\n", name.c_str(), r.hidden / r.n, r.seen / r.n,
                      r.all / r.n, r.acc / r.n, r.seconds / r.n);
        md += buf;
        std::snprintf(buf, sizeof buf, "%s,%s,%.4f,%.4f,%.4f,%.4f,%.4f\n", mask.c_str(), name.c_str(), r.hidden / r.n, r.seen / r.n,
                      r.all / r.n, r.acc / r.n, r.seconds / r.n);
        csv += buf;
      }
      md += "\n";
    }
    fs::create_directories(out_dir);
    md +=
        "\nWhere the defaults were chosen: the hidden joints' in-filling on the disjoint split's tuning part "
        "(`results/partial/tuning_fill_steps.md`, docs/method.md \"Hidden joints filled by annealed sampling\"), every other "
        "default on the validation split (`results/denoise/tuning.md`)" +
        std::string(experiments::evaluation().part == Part::Test ? "; none on this test part, which no run tunes on" : "") + ".\n";
    io::write_file_atomic(out_dir + "/summary.md", md);
    io::write_file_atomic(out_dir + "/metrics.csv", csv);
    io::write_file_atomic(out_dir + "/config.json",
                          nlohmann::json({{"windows", gts.size()}, {"frames", W}, {"noise_m", 0.04}, {"data", data}}).dump(2) + "\n");
    std::fputs(md.c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "partial_experiment: error: %s\n", e.what());
    return 1;
  }
}
