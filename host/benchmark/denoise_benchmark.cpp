// The AMASS denoising benchmark's windows, rows and scores (denoise_benchmark.hpp).
#include "host/benchmark/denoise_benchmark.hpp"

#include <chrono>
#include <cmath>

#include "host/report/motion_metrics.hpp"
#include "host/tto/prior.hpp"
#include "host/tto/smoothing.hpp"
#include "kernels/error.hpp"

namespace nrmf::benchmark {

namespace {

using Eigen::Vector3d;
constexpr int J = kCanonicalJoints;

Motion frames_of(const Motion& m, int start, int count) {
  Motion w;
  w.skeleton = m.skeleton;
  w.fps = m.fps;
  w.frames = count;
  w.root.assign(m.root.begin() + start, m.root.begin() + start + count);
  w.local.assign(m.local.begin() + long(start) * m.joints(), m.local.begin() + long(start + count) * m.joints());
  return w;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

DenoiseProtocol denoise_protocol(const std::string& name) {
  if (name == "nrmf") return {};
  if (name == "humor") return {"humor", 60, true};
  throw Error("--protocol must be nrmf (90-frame windows) or humor (60-frame windows, HuMoR's exclusions), not '" + name + "'");
}

bool humor_excluded(const AmassFile& file) {
  if (file.dataset != "HumanEva") return false;
  std::string key = file.name;
  for (char& c : key)
    if (c == '/' || c == '\\') c = '_';
  for (const char* clip : {"HumanEva_S1_Box_1_", "HumanEva_S1_Box_3_", "HumanEva_S1_Gestures_1_"})
    if (key.rfind(clip, 0) == 0) return true;
  return false;
}

std::vector<BenchmarkWindow> denoise_windows(const std::vector<AmassClip>& clips, int window, int cap) {
  std::vector<std::vector<BenchmarkWindow>> per_clip(clips.size());
  std::vector<size_t> counts;
  for (size_t c = 0; c < clips.size(); ++c) {
    for (int s = 0; s + window <= clips[c].motion.frames; s += window) per_clip[c].push_back({c, s, frames_of(clips[c].motion, s, window)});
    counts.push_back(per_clip[c].size());
  }
  const std::vector<std::vector<bool>> take = deal_round_robin(counts, cap);
  std::vector<BenchmarkWindow> out;
  for (size_t c = 0; c < clips.size(); ++c)
    for (size_t k = 0; k < per_clip[c].size(); ++k)
      if (take[c][k]) out.push_back(std::move(per_clip[c][k]));
  return out;
}

WindowTruth window_truth(const BenchmarkWindow& w, const AmassClip& clip, const SmplModel* body) {
  WindowTruth t;
  t.joints = w.truth.joint_positions();
  if (body) {
    t.shape = shape_smpl(*body, clip.betas);
    t.vertices = motion_vertices(*body, t.shape, w.truth);
  }
  return t;
}

BenchmarkScore score_window(const std::vector<Vector3d>& pred, const Motion* pred_motion, const BenchmarkWindow& w,
                            const WindowTruth& truth, const SmplModel* body) {
  if (pred.size() != truth.joints.size())
    throw Error("benchmark: a prediction of " + std::to_string(pred.size()) + " joints for a window of " +
                std::to_string(truth.joints.size()));
  BenchmarkScore s;
  s.mpjpe_mm = report::mpjpe_mm(pred, truth.joints);
  s.acc_err = report::acc_error(pred, truth.joints, w.truth.frames, J);
  if (body && pred_motion) s.vtx_mm = report::mpjpe_mm(motion_vertices(*body, truth.shape, *pred_motion), truth.vertices);
  return s;
}

DenoiseBenchmark run_denoise_benchmark(const Model& model, const FieldSet& fields, const std::vector<AmassClip>& clips,
                                       std::vector<BenchmarkWindow> windows, const DenoiseBenchmarkOptions& o,
                                       const std::function<void(int, int)>& progress) {
  DenoiseBenchmark b;
  b.windows = std::move(windows);
  if (b.windows.empty()) throw Error("benchmark denoise: no clip holds a " + std::to_string(o.protocol.window) + "-frame window at 30 fps");
  // The rows: the baselines, the default, no prior, then (asked for) each prior out of the default and alone.
  const tto::Priors base = o.denoise.priors.use;
  std::vector<std::pair<std::string, tto::Priors>> runs = {{"NRMF (default priors)", base},
                                                           {"no prior (--priors none)", tto::Priors::none()}};
  if (o.ablations)
    for (auto& run : prior_ablations(base)) runs.push_back(std::move(run));
  const std::vector<double> sigmas = {1.0, 1.5, 2.0, 3.0, 4.0};
  std::vector<BenchmarkRow> smooth(sigmas.size());
  b.rows.push_back({"noisy input", "", {}, {}});
  for (const auto& [name, priors] : runs) b.rows.push_back({name, priors.to_string(), {}, {}});
  const int W = o.protocol.window;
  for (size_t w = 0; w < b.windows.size(); ++w) {
    const BenchmarkWindow& win = b.windows[w];
    const WindowTruth truth = window_truth(win, clips[win.clip], o.body);
    const std::vector<Vector3d> y = noisy_joints(win.truth, o.noise, o.seed * 1000003ull + w);
    b.rows[0].windows.push_back(score_window(y, nullptr, win, truth, nullptr));
    for (size_t k = 0; k < sigmas.size(); ++k)
      smooth[k].windows.push_back(score_window(tto::gaussian_smooth(y, W, J, sigmas[k]), nullptr, win, truth, nullptr));
    for (size_t r = 0; r < runs.size(); ++r) {
      tto::DenoiseOptions d = o.denoise;
      d.priors.use = runs[r].second;
      const auto t0 = std::chrono::steady_clock::now();
      const tto::TaskResult result = tto::denoise(model, fields, y, W, d);
      const double sec = seconds_since(t0);
      BenchmarkScore s = score_window(result.joints, &result.motion, win, truth, o.body);
      s.seconds = sec;
      b.rows[r + 1].windows.push_back(s);
    }
    if (progress) progress(int(w + 1), int(b.windows.size()));
  }
  auto mean_of = [](BenchmarkRow& row) {
    BenchmarkScore m;
    m.vtx_mm = 0;
    for (const BenchmarkScore& s : row.windows) {
      m.mpjpe_mm += s.mpjpe_mm, m.acc_err += s.acc_err, m.seconds += s.seconds;
      m.vtx_mm = m.vtx_mm < 0 || s.vtx_mm < 0 ? -1 : m.vtx_mm + s.vtx_mm;
    }
    const double n = double(row.windows.size());
    m.mpjpe_mm /= n, m.acc_err /= n, m.seconds /= n;
    if (m.vtx_mm >= 0) m.vtx_mm /= n;
    row.mean = m;
  };
  size_t best = 0;
  for (size_t k = 0; k < sigmas.size(); ++k) {
    mean_of(smooth[k]);
    if (smooth[k].mean.mpjpe_mm < smooth[best].mean.mpjpe_mm) best = k;
  }
  b.best_sigma = sigmas[best];
  char name[96];
  std::snprintf(name, sizeof name, "Gaussian smoothing (best sigma on these windows: %g frames)", b.best_sigma);
  smooth[best].method = name;
  b.rows.insert(b.rows.begin() + 1, smooth[best]);
  for (BenchmarkRow& row : b.rows) mean_of(row);
  return b;
}

BenchmarkFiles denoise_benchmark_files(const DenoiseBenchmark& b, const std::vector<AmassClip>& clips, const DenoiseBenchmarkOptions& o,
                                       const std::string& command) {
  BenchmarkFiles f;
  auto vtx = [](double v) {
    char s[32];
    std::snprintf(s, sizeof s, "%.2f", v);
    return v < 0 ? std::string("-") : std::string(s);
  };
  std::string datasets;
  for (const AmassClip& c : clips)
    if (datasets.find(c.file.dataset) == std::string::npos) datasets += (datasets.empty() ? "" : ", ") + c.file.dataset;
  char line[512];
  std::snprintf(line, sizeof line, "%zu windows of %d frames at 30 fps (non-overlapping, from %zu clips of ", b.windows.size(),
                o.protocol.window, clips.size());
  f.summary_md = "# Denoising on AMASS (" + o.protocol.name + " protocol)\n\nCommand: `" + command + "`.\n\n" + line + datasets +
                 "), noise " + o.noise.to_string() + " (seed " + std::to_string(o.seed) +
                 ", window w drawn from seed * 1000003 + w); metrics pooled over windows: MPJPE and Vtx in mm, global, no alignment; Acc "
                 "Err in m/s^2 against the truth's accelerations." +
                 (o.body ? " Vtx: every vertex of the body model's mesh, both meshes shaped by the clip's betas (the denoiser estimates "
                           "rotations and bone lengths, not the shape)."
                         : " Vtx needs --body (an SMPL-family model .npz).") +
                 "\n\n";
  f.summary_md += "| method | MPJPE (mm) | Vtx (mm) | Acc Err (m/s^2) | seconds per window |\n|---|---|---|---|---|\n";
  f.metrics_csv = "method,priors,mpjpe_mm,vtx_mm,acc_err,seconds,windows\n";
  for (const BenchmarkRow& r : b.rows) {
    std::snprintf(line, sizeof line, "| %s | %.2f | %s | %.3f | %.3f |\n", r.method.c_str(), r.mean.mpjpe_mm, vtx(r.mean.vtx_mm).c_str(),
                  r.mean.acc_err, r.mean.seconds);
    f.summary_md += line;
    std::snprintf(line, sizeof line, "\"%s\",\"%s\",%.6f,%s,%.6f,%.4f,%zu\n", r.method.c_str(), r.priors.c_str(), r.mean.mpjpe_mm,
                  r.mean.vtx_mm < 0 ? "" : std::to_string(r.mean.vtx_mm).c_str(), r.mean.acc_err, r.mean.seconds, r.windows.size());
    f.metrics_csv += line;
  }
  f.summary_md +=
      "\nThe NRMF paper's own rows are not printed beside these: no source this repository holds states them; compare with the "
      "paper's table by hand. The Gaussian smoothing's width is the best of 1, 1.5, 2, 3, 4 frames on these very windows (an "
      "oracle baseline). Differences from the paper's protocol: docs/benchmarks.md.\n";
  f.windows_csv = "clip,start,method,mpjpe_mm,vtx_mm,acc_err,seconds\n";
  for (const BenchmarkRow& r : b.rows)
    for (size_t w = 0; w < r.windows.size(); ++w) {
      const BenchmarkScore& s = r.windows[w];
      std::snprintf(line, sizeof line, "%s,%d,\"%s\",%.6f,%s,%.6f,%.4f\n", clips[b.windows[w].clip].file.name.c_str(), b.windows[w].start,
                    r.method.c_str(), s.mpjpe_mm, s.vtx_mm < 0 ? "" : std::to_string(s.vtx_mm).c_str(), s.acc_err, s.seconds);
      f.windows_csv += line;
    }
  return f;
}

}  // namespace nrmf::benchmark
