// Experiment: field quality on the validation split. For each field and noise scale:
// MAE and Spearman of f against the nearest-training-data distance target; f on clean validation
// frames vs noisy; ROC AUC of clean frames vs the same frames with fixed-budget noise. Also the
// target audit: candidate search vs brute force (misses, mean excess).
// Usage: build/field_quality [MODEL] [DATA_DIR] [RESULTS_DIR] [BASELINE_MODEL]
//   (defaults: models/nrmf.h5, $NRMF_DATA, results/fields; with a baseline, a table of the change)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <numeric>

#include "host/training/train_model.hpp"
#include "experiment_support.hpp"
#include "host/io/text_file.hpp"
#include "kernels/mlp/evaluator.hpp"

using namespace nrmf;
namespace fs = std::filesystem;

namespace {

std::vector<double> ranks(const std::vector<double>& v) {
  std::vector<size_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> r(v.size());
  for (size_t i = 0; i < idx.size();) {
    size_t k = i;
    while (k + 1 < idx.size() && v[idx[k + 1]] == v[idx[i]]) ++k;
    for (size_t m = i; m <= k; ++m) r[idx[m]] = 0.5 * double(i + k) + 1;
    i = k + 1;
  }
  return r;
}

double spearman(const std::vector<double>& a, const std::vector<double>& b) {
  const auto ra = ranks(a), rb = ranks(b);
  const double n = double(a.size());
  const double ma = std::accumulate(ra.begin(), ra.end(), 0.0) / n, mb = std::accumulate(rb.begin(), rb.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < ra.size(); ++i) {
    sab += (ra[i] - ma) * (rb[i] - mb);
    saa += (ra[i] - ma) * (ra[i] - ma);
    sbb += (rb[i] - mb) * (rb[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// P(noisy > clean) by the Mann-Whitney statistic.
double auc(const std::vector<double>& clean, const std::vector<double>& noisy) {
  std::vector<double> all(clean);
  all.insert(all.end(), noisy.begin(), noisy.end());
  const auto r = ranks(all);
  double rn = 0;
  for (size_t i = clean.size(); i < all.size(); ++i) rn += r[i];
  const double n1 = double(noisy.size()), n0 = double(clean.size());
  return (rn - n1 * (n1 + 1) / 2) / (n1 * n0);
}

double mean_abs_error(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += std::abs(a[i] - b[i]);
  return a.empty() ? 0 : s / double(a.size());
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[size_t(q * double(v.size() - 1))];
}

std::vector<double> evaluate(const mlp::FieldNet& net, const std::vector<float>& x) {
  const int D = net.spec.input_size();
  const int n = int(x.size() / size_t(D));
  std::vector<float> f(n);
  mlp::make_fast_evaluator(net)->forward(x.data(), n, f.data());
  return {f.begin(), f.end()};
}

// Does the pose field see twists that joint positions cannot? Each joint
// with one child twists by tau about its bone, the child turning back (every joint stays where
// it was); mean f over validation frames against the exact distance that twist adds.
std::string twist_table(const Model& model, const FieldData& val) {
  const Skeleton& s = model.skeleton;
  const auto children = s.children();
  const std::vector<double> taus = {15, 45, 90, 180};
  const long n = std::min<long>(val.n, 1000);
  const int JM = kModelledJoints, D = JM * 4;
  std::string md =
      "\n## Twists that positions cannot see\n\nEach joint with one child twisted by tau about its bone, the child turned back (no "
      "joint moves), on " +
      std::to_string(n) +
      " validation frames: mean pose f, and in brackets the exact distance d_R the twist adds (the field should track it). "
      "Clean frames: f ";
  auto mean_f = [&](const std::vector<Quatd>& theta) {
    std::vector<float> x(size_t(n) * D);
    for (long i = 0; i < n; ++i) field_features(FieldKind::Pose, &theta[size_t(i) * JM], nullptr, nullptr, 1.0, &x[size_t(i) * D]);
    const auto f = evaluate(model.field(FieldKind::Pose), x);
    return std::accumulate(f.begin(), f.end(), 0.0) / double(n);
  };
  const std::vector<Quatd> clean(val.theta.begin(), val.theta.begin() + n * JM);
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.4f.\n\n| joint |", mean_f(clean));
  md += buf;
  for (double t : taus) {
    std::snprintf(buf, sizeof buf, " %d deg |", int(t));
    md += buf;
  }
  md += "\n|---|";
  for (size_t k = 0; k < taus.size(); ++k) md += "---|";
  md += "\n";
  for (int j = 1; j < s.size(); ++j) {
    if (children[size_t(j)].size() != 1) continue;
    const int c = children[size_t(j)][0];
    const Eigen::Vector3d u = s.offsets[size_t(c)].normalized();
    md += "| ";
    md += s.names[size_t(j)];
    md += " |";
    for (double t : taus) {
      std::vector<Quatd> theta = clean;
      const Quatd r = so3::exp_quat(Eigen::Vector3d(u * t * M_PI / 180));
      double added = 0;
      for (long i = 0; i < n; ++i) {
        Quatd& qj = theta[size_t(i) * JM + size_t(j - 1)];
        Quatd& qc = theta[size_t(i) * JM + size_t(c - 1)];
        qj = so3::canonical_hemisphere(qj * r), qc = so3::canonical_hemisphere(r.conjugate() * qc);
        added += pose_distance21(&theta[size_t(i) * JM], &clean[size_t(i) * JM]) / double(n);
      }
      std::snprintf(buf, sizeof buf, " %.4f (%.4f) |", mean_f(theta), added);
      md += buf;
    }
    md += "\n";
  }
  return md;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string model_path = argc > 1 ? argv[1] : std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5";
  const std::string data = experiments::data_dir_arg(argc, argv, 2);
  const std::string out_dir = experiments::arg_or(argc, argv, 3, "results/fields");
  const std::string baseline_path = experiments::arg_or(argc, argv, 4, "");
  try {
    const Model model = load_model(model_path);
    Model baseline;
    if (!baseline_path.empty()) baseline = load_model(baseline_path);
    std::string change =
        "\n## Change against the baseline model\n\nBaseline: `" + baseline_path +
        "`, the same samples and targets. MAE (strict): mean |f - strict target|, the error against the distance to the "
        "nearest training state.\n\n| field | noise scale | MAE (strict), baseline | MAE (strict), this model | Spearman (strict), "
        "baseline | Spearman (strict), this model |\n|---|---|---|---|---|---|\n";
    const auto trials = import_trials({data});
    const FieldData train = FieldData::from_states(collect_states(trials, false), kInternalFps);
    FieldData val = FieldData::from_states(collect_states(trials, true), kInternalFps);
    // Noise scales are in units of the training data's spread, for both splits.
    val.omega_spread = train.omega_spread;
    val.acc_spread = train.acc_spread;
    const long per_scale = 2000;
    std::string md = "# Field quality (validation split)\n\nCommand: `build/field_quality " + model_path +
                     (baseline_path.empty() ? std::string() : " $DATA results/fields " + baseline_path) + "`  \nModel: `" + model_path +
                     "` (git " + model.provenance.value("git_revision", "?") + "). Training states: " + std::to_string(train.n) +
                     ", validation states: " + std::to_string(val.n) +
                     ". Targets: distance (DESIGN §2) to the nearest training sample by the definition of "
                     "`docs/field-targets.md` (faiss candidates, exact re-ranking; audited in `targets.md`).\n\n";
    std::string csv = "field,scale,n,mae,spearman,mean_f,mean_target,spearman_strict,mean_target_strict\n";
    std::string audit = "# Target audit: candidate search vs brute force\n\nCommand: `build/field_quality " + model_path +
                        "`. For 300 noisy training samples per field (scales mixed as in training), the target from "
                        "faiss candidates + exact re-ranking against the same definition evaluated over all training "
                        "states.\n\n| field | candidates | misses | mean excess | max excess | mean target |\n|---|---|---|---|---|---|\n";
    md += "## Prediction vs target\n\nNoisy versions of validation frames, " + std::to_string(per_scale) +
          " per scale. *Target*: the training definition (docs/field-targets.md), whose candidate set always "
          "holds the sample's source, here the clean validation frame. *Strict*: distance to training states only "
          "(the validation frame itself is not data), which also measures how far validation lies from training.\n\n"
          "| field | noise scale | MAE | Spearman | mean f | mean target | Spearman (strict) | mean strict target | MAE (strict) |\n"
          "|---|---|---|---|---|---|---|---|---|\n";
    std::string dist =
        "\n## f on clean validation frames vs noisy (fixed budget)\n\n| field | budget | clean mean | clean p95 | noisy mean | noisy p5 | "
        "AUC |\n|---|---|---|---|---|---|---|\n";
    NoiseConfig noise;
    bool floors = true;
    for (int k = 0; k < 3; ++k) {
      const FieldKind kind = FieldKind(k);
      const mlp::FieldNet& net = model.field(kind);
      const TargetFinder finder(train, kind, noise);
      const auto& scales = kind == FieldKind::Pose ? noise.pose_sigmas : noise.motion_scales;
      std::vector<double> all_f, all_t, all_strict;
      for (size_t si = 0; si < scales.size(); ++si) {
        NoiseConfig one = noise;
        (kind == FieldKind::Pose ? one.pose_sigmas : one.motion_scales) = {scales[si]};
        SampleSet s = make_noisy_samples(val, kind, per_scale, one, 1000 + 10 * k + si);
        s.source_in_data = false;
        finder.compute(s);
        const auto f = evaluate(net, sample_features(s, kInternalFps));
        // Primary target: the training definition, whose neighbourhood always holds the sample's
        // source state, here the clean validation frame (a plausible state the data did not
        // contain). Strict: training states only.
        std::vector<double> t(s.n), strict(s.target.begin(), s.target.end());
        for (long i = 0; i < s.n; ++i) {
          const size_t a = size_t(i) * kModelledJoints, b = size_t(s.source[i]) * kModelledJoints;
          const double own = kind == FieldKind::Pose       ? pose_distance21(&s.theta[a], &val.theta[b])
                             : kind == FieldKind::Velocity ? motion_distance21(&s.omega[a], &val.omega[b], kInternalFps)
                                                           : motion_distance21(&s.acc[a], &val.acc[b], kInternalFps * kInternalFps);
          t[i] = std::min(strict[i], own);
        }
        double mae = 0, mf = 0, mt = 0, ms = 0;
        for (size_t i = 0; i < f.size(); ++i) mae += std::abs(f[i] - t[i]), mf += f[i], mt += t[i], ms += strict[i];
        mae /= double(f.size()), mf /= double(f.size()), mt /= double(f.size()), ms /= double(f.size());
        const double rho = spearman(f, t), rho_strict = spearman(f, strict), mae_strict = mean_abs_error(f, strict);
        char line[320];
        std::snprintf(line, sizeof line, "| %s | %g | %.5f | %.3f | %.5f | %.5f | %.3f | %.5f | %.5f |\n", field_name(kind), scales[si],
                      mae, rho, mf, mt, rho_strict, ms, mae_strict);
        md += line;
        if (!baseline_path.empty()) {
          const auto fb = evaluate(baseline.field(kind), sample_features(s, kInternalFps));
          std::snprintf(line, sizeof line, "| %s | %g | %.5f | %.5f | %.3f | %.3f |\n", field_name(kind), scales[si],
                        mean_abs_error(fb, strict), mae_strict, spearman(fb, strict), rho_strict);
          change += line;
        }
        std::snprintf(line, sizeof line, "%s,%g,%zu,%.6f,%.4f,%.6f,%.6f,%.4f,%.6f\n", field_name(kind), scales[si], f.size(), mae, rho, mf,
                      mt, rho_strict, ms);
        csv += line;
        all_f.insert(all_f.end(), f.begin(), f.end());
        all_t.insert(all_t.end(), t.begin(), t.end());
        all_strict.insert(all_strict.end(), strict.begin(), strict.end());
      }
      const double rho_all = spearman(all_f, all_t), rho_all_strict = spearman(all_f, all_strict);
      floors = floors && rho_all >= 0.9;
      char line[256];
      std::snprintf(line, sizeof line, "| %s | all scales | | **%.3f** | | | %.3f | |\n", field_name(kind), rho_all, rho_all_strict);
      md += line;

      // AUC: clean validation frames vs the same frames with a fixed noise budget.
      const double budget = kind == FieldKind::Pose ? 0.3 : 2.0;
      NoiseConfig fixed = noise;
      fixed.fixed_budget = true;
      (kind == FieldKind::Pose ? fixed.pose_sigmas : fixed.motion_scales) = {budget};
      SampleSet s = make_noisy_samples(val, kind, 4000, fixed, 77 + k);
      const auto fn = evaluate(net, sample_features(s, kInternalFps));
      const std::vector<float> xc_all = data_features(val, kind);
      const int D = net.spec.input_size();
      std::vector<float> xc;
      for (long i = 0; i < s.n; ++i) xc.insert(xc.end(), &xc_all[size_t(s.source[i]) * D], &xc_all[size_t(s.source[i]) * D] + D);
      const auto fc = evaluate(net, xc);
      const double a = auc(fc, fn);
      floors = floors && a >= 0.95;
      double mc = std::accumulate(fc.begin(), fc.end(), 0.0) / double(fc.size()),
             mn = std::accumulate(fn.begin(), fn.end(), 0.0) / double(fn.size());
      std::snprintf(line, sizeof line, "| %s | %g%s | %.5f | %.5f | %.5f | %.5f | **%.4f** |\n", field_name(kind), budget,
                    kind == FieldKind::Pose ? " rad mean per joint" : " x data spread", mc, quantile(fc, 0.95), mn, quantile(fn, 0.05), a);
      dist += line;

      // Audit of the candidate search on training samples.
      SampleSet as = make_noisy_samples(train, kind, 300, noise, 5000 + k);
      finder.compute(as);
      int misses = 0;
      double excess = 0, max_excess = 0, mean_t = 0;
      std::vector<double> ex(as.n);
#pragma omp parallel for schedule(dynamic)
      for (long i = 0; i < as.n; ++i) ex[i] = double(as.target[i]) - finder.exact(as, i);
      for (long i = 0; i < as.n; ++i) {
        misses += ex[i] > 1e-6;
        excess += ex[i];
        max_excess = std::max(max_excess, ex[i]);
        mean_t += as.target[i];
      }
      std::snprintf(line, sizeof line, "| %s | %d (K = %d) | %.1f %% | %.2e | %.2e | %.4f |\n", field_name(kind), noise.candidates,
                    noise.neighbours, 100.0 * misses / double(as.n), excess / double(as.n), max_excess, mean_t / double(as.n));
      audit += line;
    }
    md +=
        "\nNoise scales: pose = sigma (rad) of the NRDF total angle; velocity/acceleration = sigma of the budget in "
        "units of the training data's mean per-joint |w|/fps (resp. |a|/fps^2).\n";
    md += dist;
    md +=
        "\nPose AUC: every joint rotated about a random axis, per-joint angles summing to a mean of 0.3 rad. Velocity/"
        "acceleration AUC: the *implausible* scale, a per-joint perturbation whose mean magnitude is 2x the data spread.\n";
    md += twist_table(model, val);
    if (!baseline_path.empty()) md += change;
    md +=
        std::string("\nFloors (Spearman >= 0.9 over all scales against the target, AUC >= 0.95): ") + (floors ? "met" : "NOT met") + ".\n";
    fs::create_directories(out_dir);
    io::write_file_atomic(out_dir + "/summary.md", md);
    io::write_file_atomic(out_dir + "/metrics.csv", csv);
    io::write_file_atomic(out_dir + "/targets.md", audit);
    io::write_file_atomic(out_dir + "/config.json",
                          nlohmann::json({{"model", model_path}, {"data", data}, {"samples_per_scale", per_scale}}).dump(2) + "\n");
    std::fputs(md.c_str(), stdout);
    std::fputs(audit.c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "field_quality: error: %s\n", e.what());
    return 1;
  }
}
