// The 3DPW fitting benchmark's windows, rows, scores and files (fit2d_benchmark.hpp).
#include "host/benchmark/fit2d_benchmark.hpp"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>

#include "host/io/npy.hpp"
#include "host/io/npz.hpp"
#include "host/tto/prior.hpp"
#include "kernels/error.hpp"
#include "kernels/so3/so3.hpp"

namespace nrmf::benchmark {

using Eigen::Vector3d;
constexpr int J = kCanonicalJoints;

const std::array<int, 14>& lsp_joints() {
  static const std::array<int, 14> j = {8, 5, 2, 1, 4, 7, 21, 19, 17, 16, 18, 20, 12, 15};
  return j;
}

namespace {

// The 14 LSP joints of one frame, less their pelvis (the hips' midpoint, VIBE's).
Eigen::Matrix<double, 3, 14> lsp_centred(const Vector3d* frame) {
  Eigen::Matrix<double, 3, 14> m;
  for (int k = 0; k < 14; ++k) m.col(k) = frame[lsp_joints()[size_t(k)]];
  const Vector3d pelvis = 0.5 * (m.col(2) + m.col(3));
  return m.colwise() - pelvis;
}

double mean_distance(const Eigen::Matrix<double, 3, 14>& a, const Eigen::Matrix<double, 3, 14>& b) {
  return (a - b).colwise().norm().mean();
}

// A per-frame SMPL estimate in camera coordinates (--init) as the turned world's 22 joints.
std::vector<Vector3d> estimate_from_file(const std::string& path, const SmplModel& body, const ThreedpwSequence& s) {
  const npz::Members f = npz::read(path);
  auto get = [&](const char* key) {
    return npz::numeric_member(
        f, key, path, std::string("no '") + key + "' (an --init estimate holds poses (N, 72), betas (10) or (N, 10), trans (N, 3))");
  };
  const npy::Array poses = get("poses"), betas = get("betas"), trans = get("trans");
  npy::require_shape(poses, {s.frames, 72}, path + ":poses");
  npy::require_shape(trans, {s.frames, 3}, path + ":trans");
  const bool per_frame = betas.shape.size() == 2;
  if (per_frame ? betas.shape[0] != s.frames : betas.shape.size() != 1)
    throw Error(path + ": betas must be (10) or (" + std::to_string(s.frames) + ", 10), found " + npy::shape_string(betas.shape));
  const long nb = betas.shape.back();
  std::vector<Vector3d> out;
  std::vector<Quatd> local(24);
  std::vector<Vector3d> joints;
  SmplShape shape;
  for (int k = 0; k < s.frames; ++k) {
    if (k == 0 || per_frame)
      shape = shape_smpl(
          body, std::vector<double>(betas.data.begin() + (per_frame ? k * nb : 0), betas.data.begin() + (per_frame ? k * nb : 0) + nb));
    for (int j = 0; j < 24; ++j) {
      const double* a = &poses.data[size_t(k) * 72 + size_t(3 * j)];
      local[size_t(j)] = so3::exp_quat(Vector3d(a[0], a[1], a[2]));
    }
    const Vector3d pelvis =
        shape.joints[0] + Vector3d(trans.data[size_t(3 * k)], trans.data[size_t(3 * k + 1)], trans.data[size_t(3 * k + 2)]);
    skin_smpl(body, shape, local.data(), std::min<int>(24, int(body.joints)), pelvis, &joints);
    const Camera& c = s.cameras[size_t(k)];
    for (int j = 0; j < J; ++j) out.push_back(c.R.transpose() * (joints[size_t(j)] - c.t));
  }
  return out;
}

}  // namespace

std::vector<Vector3d> synthetic_estimate(const std::vector<Vector3d>& truth, const std::vector<Camera>& cameras, std::mt19937_64& rng) {
  std::normal_distribution<double> jitter(0, 0.05), depth(0, 0.10);
  std::vector<Vector3d> out(truth.size());
  for (size_t t = 0; t < cameras.size(); ++t) {
    const Vector3d axis = cameras[t].R.transpose().col(2);
    const double dz = depth(rng);
    for (int j = 0; j < J; ++j) {
      const double x = jitter(rng), y = jitter(rng), z = jitter(rng);
      out[t * J + size_t(j)] = truth[t * J + size_t(j)] + Vector3d(x, y, z) + dz * axis;
    }
  }
  return out;
}

std::vector<Fit2dWindow> fit2d_windows(int frames, int length) {
  std::vector<Fit2dWindow> out;
  if (frames < 3) return out;
  if (frames <= length) return {{0, 0, 0, frames, 0}};
  for (int s = 0; s < frames; s += length) {
    const int start = std::min(s, frames - length);
    out.push_back({0, 0, start, length, s});
    if (start != s) break;
  }
  return out;
}

Fit2dScore Fit2dRow::mean() const {
  Fit2dScore m = sum;
  const double n = double(std::max<size_t>(1, sum.frames));
  m.mpjpe /= n, m.pa_mpjpe /= n, m.trans /= n;
  m.mpvpe = sum.mpvpe < 0 ? -1 : sum.mpvpe / n;
  m.accel_err = sum.accel_frames ? sum.accel_err / double(sum.accel_frames) : 0;
  m.seconds = windows.empty() ? 0 : sum.seconds / double(windows.size());
  return m;
}

Fit2dBenchmark run_fit2d_benchmark(const Model& model, const FieldSet& fields, const SmplModel& body, const std::vector<std::string>& files,
                                   const Fit2dBenchmarkOptions& o, const std::function<void(int, int)>& progress) {
  Fit2dBenchmark b;
  std::vector<ThreedpwSequence> seqs;
  for (const std::string& f : files) {
    seqs.push_back(read_threedpw_sequence(f, body));
    b.sequences.push_back(seqs.back().name);
  }
  // Windows per track, then at most max_windows dealt round-robin over the tracks.
  std::vector<std::vector<Fit2dWindow>> per_track;
  for (size_t s = 0; s < seqs.size(); ++s)
    for (size_t p = 0; p < seqs[s].persons.size(); ++p) {
      std::vector<Fit2dWindow> w = fit2d_windows(seqs[s].frames, o.window);
      for (Fit2dWindow& x : w) x.sequence = s, x.person = p;
      per_track.push_back(std::move(w));
    }
  b.tracks = per_track.size();
  std::vector<size_t> counts;
  for (const auto& t : per_track) counts.push_back(t.size());
  const std::vector<std::vector<bool>> take = deal_round_robin(counts, o.max_windows);
  for (size_t t = 0; t < per_track.size(); ++t)
    for (size_t k = 0; k < per_track[t].size(); ++k)
      if (take[t][k]) b.windows.push_back(per_track[t][k]);
  if (b.windows.empty()) throw Error("benchmark fit2d: no person track of 3 frames or more");

  const tto::Priors base = o.fit.priors.use;
  std::vector<std::pair<std::string, tto::Priors>> runs = {
      {"no prior (--priors none: reprojection, the estimate's pull, smoothness)", tto::Priors::none()},
      {"NRMF (fit2d's default priors)", base}};
  if (o.ablations)
    for (auto& run : prior_ablations(base)) runs.push_back(std::move(run));
  b.rows.push_back(
      {o.init_dir.empty() ? "initial estimate (synthetic: truth + 5 cm per joint + 10 cm in depth per frame)" : "initial estimate (--init)",
       "",
       {},
       {}});
  for (const auto& [name, priors] : runs) b.rows.push_back({name, priors.to_string(), {}, {}});

  std::map<std::pair<size_t, size_t>, std::vector<Vector3d>> estimates;  // --init, per track
  for (size_t w = 0; w < b.windows.size(); ++w) {
    const Fit2dWindow& win = b.windows[w];
    const ThreedpwSequence& s = seqs[win.sequence];
    const ThreedpwPerson& person = s.persons[win.person];
    const int W = win.length;
    auto slice = [&](const std::vector<Vector3d>& x) {
      return std::vector<Vector3d>(x.begin() + long(win.start) * J, x.begin() + long(win.start + W) * J);
    };
    const std::vector<Vector3d> truth = slice(person.joints);
    const std::vector<Camera> cams(s.cameras.begin() + win.start, s.cameras.begin() + win.start + W);
    std::vector<double> kp(person.keypoints.begin() + long(win.start) * J * 3, person.keypoints.begin() + long(win.start + W) * J * 3);
    for (int t = 0; t < W; ++t)
      if (!person.valid[size_t(win.start + t)])
        for (int j = 0; j < J; ++j) kp[(size_t(t) * J + size_t(j)) * 3 + 2] = 0;
    std::vector<Vector3d> init;
    if (o.init_dir.empty()) {
      std::mt19937_64 rng(o.seed * 1000003ull + w);
      init = synthetic_estimate(truth, cams, rng);
    } else {
      auto key = std::make_pair(win.sequence, win.person);
      if (!estimates.count(key))
        estimates[key] = estimate_from_file(
            (std::filesystem::path(o.init_dir) / (s.name + "_" + std::to_string(win.person) + ".npz")).string(), body, s);
      init = slice(estimates[key]);
    }
    // The scored frames: valid ones from scored_from on; Acc Err where both neighbours are scored too.
    std::vector<bool> scored(static_cast<size_t>(W), false);
    for (int t = 0; t < W; ++t) scored[size_t(t)] = win.start + t >= win.scored_from && person.valid[size_t(win.start + t)];
    std::vector<std::vector<Vector3d>> truth_mesh(static_cast<size_t>(W));
    auto score = [&](const std::vector<Vector3d>& pred, const Motion* motion, double seconds) {
      Fit2dScore sc;
      sc.seconds = seconds;
      std::vector<Vector3d> mesh;
      std::vector<Eigen::Matrix<double, 3, 14>> P(static_cast<size_t>(W)), G(static_cast<size_t>(W));
      for (int t = 0; t < W; ++t) P[size_t(t)] = lsp_centred(&pred[size_t(t) * J]), G[size_t(t)] = lsp_centred(&truth[size_t(t) * J]);
      std::vector<Vector3d> verts;
      if (motion) verts = motion_vertices(body, person.shape, *motion);
      const size_t V = size_t(body.vertices);
      for (int t = 0; t < W; ++t) {
        if (!scored[size_t(t)]) continue;
        const auto& p = P[size_t(t)];
        const auto& g = G[size_t(t)];
        sc.mpjpe += 1000 * mean_distance(p, g);
        const Eigen::Matrix4d T = Eigen::umeyama(p, g, true);
        sc.pa_mpjpe += 1000 * mean_distance((T.topLeftCorner<3, 3>() * p).colwise() + T.topRightCorner<3, 1>(), g);
        sc.trans += 1000 * (pred[size_t(t) * J] - truth[size_t(t) * J]).norm();
        if (motion) {
          if (truth_mesh[size_t(t)].empty()) truth_mesh[size_t(t)] = threedpw_vertices(body, s, person, win.start + t);
          const Vector3d pp = 0.5 * (pred[size_t(t) * J + 1] + pred[size_t(t) * J + 2]),
                         gp = 0.5 * (truth[size_t(t) * J + 1] + truth[size_t(t) * J + 2]);
          double e = 0;
          for (size_t v = 0; v < V; ++v) e += ((verts[size_t(t) * V + v] - pp) - (truth_mesh[size_t(t)][v] - gp)).norm();
          sc.mpvpe = std::max(0.0, sc.mpvpe) + 1000 * e / double(V);
        }
        ++sc.frames;
        if (t >= 1 && t + 1 < W && scored[size_t(t - 1)] && scored[size_t(t + 1)]) {
          const Eigen::Matrix<double, 3, 14> a =
              (P[size_t(t + 1)] - 2 * P[size_t(t)] + P[size_t(t - 1)]) - (G[size_t(t + 1)] - 2 * G[size_t(t)] + G[size_t(t - 1)]);
          sc.accel_err += 1000 * a.colwise().norm().mean(), ++sc.accel_frames;
        }
      }
      return sc;
    };
    auto add = [&](Fit2dRow& row, const Fit2dScore& sc) {
      row.windows.push_back(sc);
      row.sum.mpjpe += sc.mpjpe, row.sum.pa_mpjpe += sc.pa_mpjpe, row.sum.trans += sc.trans, row.sum.accel_err += sc.accel_err;
      row.sum.seconds += sc.seconds, row.sum.frames += sc.frames, row.sum.accel_frames += sc.accel_frames;
      row.sum.mpvpe = sc.mpvpe < 0 ? row.sum.mpvpe : std::max(0.0, row.sum.mpvpe) + sc.mpvpe;
    };
    add(b.rows[0], score(init, nullptr, 0));
    for (size_t r = 0; r < runs.size(); ++r) {
      tto::Fit2dOptions opt = o.fit;
      opt.priors.use = runs[r].second;
      opt.frame_cameras = cams;
      const auto t0 = std::chrono::steady_clock::now();
      const tto::TaskResult res = tto::fit2d(model, fields, cams[0], kp, init, W, opt);
      const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      add(b.rows[r + 1], score(res.joints, &res.motion, sec));
    }
    if (progress) progress(int(w + 1), int(b.windows.size()));
  }
  for (const Fit2dWindow& win : b.windows)
    for (int t = std::max(win.start, win.scored_from); t < win.start + win.length; ++t)
      b.valid_frames += seqs[win.sequence].persons[win.person].valid[size_t(t)];
  return b;
}

BenchmarkFiles fit2d_benchmark_files(const Fit2dBenchmark& b, const Fit2dBenchmarkOptions& o, const std::string& command) {
  BenchmarkFiles f;
  char line[640];
  std::snprintf(line, sizeof line,
                "%zu windows of up to %d frames from %zu person tracks of %zu sequences; %zu valid frames scored (campose_valid and "
                "more than 6 of the 18 keypoints above 0.3, VIBE's filter), each once.",
                b.windows.size(), o.window, b.tracks, b.sequences.size(), b.valid_frames);
  f.summary_md = "# Monocular fitting on 3DPW\n\nCommand: `" + command + "`.\n\n" + line +
                 " Keypoints: 3DPW's poses2d (OpenPose COCO-18) mapped onto the canonical joints; one camera per frame (cam_intrinsics, "
                 "cam_poses), the world turned so the cameras' mean image-up is +Y. MPJPE and PA-MPJPE: the 14 LSP joints taken from "
                 "SMPL's joints, less the hips' midpoint (PA: per-frame similarity Procrustes); MPVPE: every vertex, both meshes less "
                 "their hips' midpoint, the prediction skinned with the truth's betas; Acc Err: the 14 centred joints' second "
                 "differences against the truth's, mm/frame^2, within each window; Trans: the pelvis's distance from the truth's "
                 "in the world.\n\n"
                 "| method | MPJPE (mm) | PA-MPJPE (mm) | MPVPE (mm) | Acc Err (mm/frame^2) | Trans (mm) | seconds per window |\n"
                 "|---|---|---|---|---|---|---|\n";
  f.metrics_csv = "method,priors,mpjpe_mm,pa_mpjpe_mm,mpvpe_mm,accel_err,trans_mm,seconds,frames\n";
  for (const Fit2dRow& r : b.rows) {
    const Fit2dScore m = r.mean();
    char vtx[32] = "-";
    if (m.mpvpe >= 0) std::snprintf(vtx, sizeof vtx, "%.2f", m.mpvpe);
    std::snprintf(line, sizeof line, "| %s | %.2f | %.2f | %s | %.2f | %.1f | %.3f |\n", r.method.c_str(), m.mpjpe, m.pa_mpjpe, vtx,
                  m.accel_err, m.trans, m.seconds);
    f.summary_md += line;
    std::snprintf(line, sizeof line, "\"%s\",\"%s\",%.10g,%.10g,%s,%.10g,%.10g,%.4f,%zu\n", r.method.c_str(), r.priors.c_str(), m.mpjpe,
                  m.pa_mpjpe, m.mpvpe < 0 ? "" : std::to_string(m.mpvpe).c_str(), m.accel_err, m.trans, m.seconds, m.frames);
    f.metrics_csv += line;
  }
  f.summary_md +=
      "\nReported for comparison (their own initialisers, not this synthetic one): VIBE's MPJPE 93.59, PA-MPJPE 56.56, PVE 113.41, "
      "ACCEL_ERR 27.99 (VIBE's doc/eval.md). The NRMF paper's 3DPW rows are not printed: no source this repository holds states their "
      "protocol. Differences: docs/benchmarks.md.\n";
  f.windows_csv = "sequence,person,start,method,mpjpe_mm,pa_mpjpe_mm,accel_err,trans_mm,frames,seconds\n";
  for (const Fit2dRow& r : b.rows)
    for (size_t w = 0; w < r.windows.size(); ++w) {
      const Fit2dScore& s = r.windows[w];
      const double n = double(std::max<size_t>(1, s.frames));
      std::snprintf(line, sizeof line, "%s,%zu,%d,\"%s\",%.6f,%.6f,%.6f,%.6f,%zu,%.4f\n", b.sequences[b.windows[w].sequence].c_str(),
                    b.windows[w].person, b.windows[w].start, r.method.c_str(), s.mpjpe / n, s.pa_mpjpe / n,
                    s.accel_frames ? s.accel_err / double(s.accel_frames) : 0.0, s.trans / n, s.frames, s.seconds);
      f.windows_csv += line;
    }
  return f;
}

}  // namespace nrmf::benchmark
