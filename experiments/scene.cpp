// Experiment: scene-aware fitting, PROX-style. No PROX recording is available here, so
// each validation window gets a synthetic scene built around its ground truth: the floor under its
// lowest body sphere, a bench-high box beside the path, a wall on the other side and a low step
// ahead, each placed a few centimetres from the nearest ground-truth sphere so that the truth
// never penetrates them; the scene is written as a PROX SDF grid and read back through the PROX
// reader. The motion is corrupted as in the fit2d experiment (2-D keypoints, 3-D estimate), and
// as in the denoise experiment (4 cm joint noise); fits run with and without the scene term and
// the priors. Columns as PROX reports them.
// Usage: build/scene_experiment [WINDOWS] [DATA_DIR] [RESULTS_DIR] [key=value ...]
//   keys: w_penetration, w_contact, contact_distance (the scene term's options)
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>

#include "experiment_support.hpp"
#include "host/model/backend.hpp"
#include "host/io/scene_sdf.hpp"
#include "host/io/text_file.hpp"
#include "host/tto/denoise.hpp"
#include "host/tto/fit2d.hpp"

using namespace nrmf;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {

constexpr int J = kCanonicalJoints, W = 90, kDim = 128;
constexpr double kPenetrationTolerance = 0.001;  // deeper than 1 mm counts as a collision
constexpr double kContactDistance = 0.02;        // PROX-style contact: a foot within 2 cm of a surface

struct Box {
  Vector3d centre, half;
  double sdf(const Vector3d& p) const {
    const Vector3d q = (p - centre).cwiseAbs() - half;
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  }
};

// The ground truth's body spheres' smallest clearance from a signed distance.
template <typename Sdf>
double truth_clearance(const std::vector<Vector3d>& g, const std::vector<tto::ScenePoint>& points, const Sdf& sdf) {
  double best = 1e9;
  for (int t = 0; t < W; ++t)
    for (const auto& q : points) {
      const Vector3d p = (1 - q.s) * g[size_t(t) * J + q.parent] + q.s * g[size_t(t) * J + q.child];
      best = std::min(best, sdf(p) - q.radius);
    }
  return best;
}

// A box of the given size, on the floor, pushed along `dir` from `from` until its nearest
// ground-truth sphere is `gap` away.
Box place(const std::vector<Vector3d>& g, const std::vector<tto::ScenePoint>& points, const Vector3d& from, const Vector3d& dir,
          const Vector3d& half, double floor, double gap) {
  Box b{from, half};
  double lo = 0, hi = 6;
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    b.centre = from + mid * dir;
    b.centre.y() = floor + half.y();
    (truth_clearance(g, points, [&](const Vector3d& p) { return b.sdf(p); }) < gap ? lo : hi) = mid;
  }
  b.centre = from + hi * dir;
  b.centre.y() = floor + half.y();
  return b;
}

struct SceneBuild {
  SceneSdf grid;
  std::vector<Box> boxes;
  double floor = 0;
};

SceneBuild build_scene(const std::vector<Vector3d>& g, const std::vector<tto::ScenePoint>& points) {
  SceneBuild s;
  s.floor = truth_clearance(g, points, [](const Vector3d& p) { return p.y(); });
  // The path's direction on the floor (or +X for motion in place), and its side.
  Vector3d start = g[0], end = g[size_t(W - 1) * J], mid = Vector3d::Zero();
  for (int t = 0; t < W; ++t) mid += g[size_t(t) * J] / W;
  Vector3d fwd = end - start;
  fwd.y() = 0;
  fwd = fwd.norm() > 0.3 ? fwd.normalized() : Vector3d::UnitX();
  const Vector3d side = Vector3d::UnitY().cross(fwd).normalized();
  s.boxes.push_back(place(g, points, mid, side, Vector3d(0.6, 0.22, 0.2).cwiseMax(0.0), s.floor, 0.06));  // a bench beside the path
  s.boxes.push_back(place(g, points, mid, -side, Vector3d(1.5, 1.2, 0.05), s.floor, 0.10));               // a wall on the other side
  s.boxes.push_back(place(g, points, end, fwd, Vector3d(0.5, 0.08, 0.5), s.floor, 0.04));                 // a low step ahead
  // The bench and the wall run along the path: turn their long side with it.
  for (int k = 0; k < 2; ++k) {
    Box& b = s.boxes[size_t(k)];
    if (std::abs(fwd.z()) > std::abs(fwd.x())) std::swap(b.half.x(), b.half.z());
  }
  const double floor = s.floor;
  const std::vector<Box> boxes = s.boxes;
  auto sdf = [&](const Vector3d& p) {
    double d = p.y() - floor;
    for (const Box& b : boxes) d = std::min(d, b.sdf(p));
    return d;
  };
  Vector3d lo = g[0], hi = g[0];
  for (const auto& p : g) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  lo -= Vector3d(1.2, 0, 1.2), hi += Vector3d(1.2, 0.6, 1.2);
  lo.y() = floor - 0.3;
  s.grid = sample_sdf(sdf, lo, hi, kDim);
  return s;
}

struct SceneMetrics {
  double mpjpe = 0, acc = 0, non_collision = 0, contact = 0, depth_mm = 0, seconds = 0;
  int n = 0;
};

void add(SceneMetrics& m, const std::vector<Vector3d>& p, const std::vector<Vector3d>& g, const SceneSdf& scene,
         const std::vector<tto::ScenePoint>& points, double seconds) {
  int free = 0, contact = 0;
  double depth = 0;
  for (int t = 0; t < W; ++t) {
    double worst = 0;
    for (const auto& q : points) worst = std::min(worst, tto::sphere_clearance(scene, q, &p[size_t(t) * J]));
    free += worst >= -kPenetrationTolerance;
    depth += -worst;
    bool touch = false;
    for (int j : tto::kFootJoints)
      touch = touch || std::abs(scene.distance(p[size_t(t) * J + j]) - tto::bone_radius(j)) <= kContactDistance;
    contact += touch;
  }
  m.mpjpe += experiments::mpjpe_mm(p, g), m.acc += experiments::acc_error(p, g, W, J);
  m.non_collision += double(free) / W, m.contact += double(contact) / W, m.depth_mm += 1000 * depth / W, m.seconds += seconds, ++m.n;
}

}  // namespace

int main(int argc, char** argv) {
  const int max_windows = argc > 1 ? std::atoi(argv[1]) : 12;
  const std::string data = experiments::data_dir_arg(argc, argv, 2);
  const std::string out_dir = experiments::arg_or(argc, argv, 3, "results/scene");
  tto::SceneOptions so;
  if (!experiments::apply_overrides(argc, argv, 4, "scene_experiment",
                                    {{"w_penetration", [&](double x) { so.w_penetration = x; }},
                                     {"w_contact", [&](double x) { so.w_contact = x; }},
                                     {"contact_distance", [&](double x) { so.contact_distance = x; }}}))
    return 2;
  try {
    const Model model = load_model(experiments::model_path());
    const FieldSet fields = cpu_field_set(model);
    const auto trials = experiments::evaluation_trials(data);
    const std::vector<std::vector<Vector3d>> gts = experiments::validation_windows(trials, W, max_windows);
    const std::vector<tto::ScenePoint> points = tto::body_scene_points();
    const fs::path scratch = fs::temp_directory_path() / ("nrmf_scene_experiment_" + std::to_string(::getpid()));
    fs::create_directories(scratch);
    const char* names[] = {"ground truth",
                           "fit2d: initial per-frame estimate",
                           "fit2d: data only (no prior, no scene)",
                           "fit2d: NRMF (priors, no scene)",
                           "fit2d: data + scene term (no prior)",
                           "fit2d: NRMF + scene term",
                           "denoise: noisy input (4 cm)",
                           "denoise: NRMF (priors, no scene)",
                           "denoise: NRMF + scene term"};
    constexpr int kRows = 9;
    SceneMetrics rows[kRows];
    double read_seconds = 0;
    for (size_t w = 0; w < gts.size(); ++w) {
      const auto& g = gts[w];
      const SceneBuild built = build_scene(g, points);
      // (One string at a time: GCC 12 gives a false -Wrestrict for "w" + std::to_string(w).)
      std::string name = std::to_string(w);
      name.insert(0, 1, 'w');
      const std::string path = (scratch / (name + ".json")).string();
      write_scene(built.grid, path);
      const auto r0 = std::chrono::steady_clock::now();
      const SceneSdf scene = read_scene(path);
      read_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count();
      add(rows[0], g, g, scene, points, 0);

      // fit2d's corruption (experiments::corrupt_for_fit2d), then denoise's 4 cm joint noise.
      std::mt19937_64 rng(500 + w);
      const experiments::Fit2dCorruption corrupted = experiments::corrupt_for_fit2d(g, W, rng);
      const Camera& cam = corrupted.cam;
      const std::vector<double>& kp = corrupted.keypoints;
      const std::vector<Vector3d>& init = corrupted.init;
      std::normal_distribution<double> noise(0, 0.04);
      std::vector<Vector3d> noisy(g.size());
      for (size_t k = 0; k < g.size(); ++k) noisy[k] = g[k] + Vector3d(noise(rng), noise(rng), noise(rng));
      add(rows[1], init, g, scene, points, 0);
      for (int r = 2; r <= 5; ++r) {
        tto::Fit2dOptions o;
        if (r == 2 || r == 4) o.priors.use = tto::Priors::none();
        if (r >= 4) o.scene = so, o.scene.scene = &scene;
        const auto t0 = std::chrono::steady_clock::now();
        const auto res = tto::fit2d(model, fields, cam, kp, init, W, o);
        add(rows[r], res.joints, g, scene, points, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      add(rows[6], noisy, g, scene, points, 0);
      for (int r = 7; r <= 8; ++r) {
        tto::DenoiseOptions o;
        if (r == 8) o.scene = so, o.scene.scene = &scene;
        const auto t0 = std::chrono::steady_clock::now();
        // Both denoise rows at the body's own size: the scene is in metres, so the scene row cannot
        // be scaled, and the comparison is of the scene term alone.
        o.normalise_body_scale = false;
        const auto res = tto::denoise(model, fields, noisy, W, o);
        add(rows[r], res.joints, g, scene, points, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      std::fprintf(stderr, "window %zu/%zu\n", w + 1, gts.size());
    }
    // Reading a PROX-size grid (256^3), the floor of the issue.
    double read256 = 0;
    {
      const SceneSdf big = sample_sdf([](const Vector3d& p) { return p.y(); }, Vector3d(-3, -1, -3), Vector3d(3, 3, 3), 256);
      const std::string path = (scratch / "big.json").string();
      write_scene(big, path);
      const auto t0 = std::chrono::steady_clock::now();
      const SceneSdf back = read_scene(path);
      read256 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    fs::remove_all(scratch);

    char head[1600];
    std::snprintf(head, sizeof head,
                  "# Scene-aware fitting, PROX-style (%s, synthetic scenes)\n\n"
                  "Command: `build/scene_experiment %d%s`. %zu windows of %d frames. **The scenes are synthetic** (no PROX "
                  "recording is available here): around each window's ground truth, the floor under its lowest body sphere, a "
                  "bench-high box (0.44 m) beside the path 6 cm from the nearest ground-truth sphere, a wall on the other side "
                  "10 cm away and a 16 cm step ahead 4 cm away, so the truth never penetrates them; each is sampled on a "
                  "%d^3 grid in PROX's format (SCENE.json + SCENE_sdf.npy) and read back by the PROX reader. The body is 64 "
                  "spheres along its bones (radii in host/tto/scene.cpp). fit2d rows: the fit2d experiment's corruption "
                  "(frontal camera 6 m away, 2 px keypoint noise, 10 %% dropped, a 3-D estimate with 5 cm jitter and a 10 cm "
                  "per-frame depth error); denoise rows: 4 cm joint noise. Scene term: w_penetration %g, w_contact %g, "
                  "contact within %g m at the start.\n\n"
                  "Columns as PROX reports them: non-collision = share of frames where no sphere is more than %.0f mm "
                  "inside the scene; contact = share of frames with a foot joint's sphere within %.0f cm of a surface; "
                  "penetration = the frame's deepest sphere penetration, averaged over frames.\n\n"
                  "| method | MPJPE (mm) | Acc Err (m/s^2) | non-collision | contact | mean penetration (mm) | runtime per clip (s) |\n"
                  "|---|---|---|---|---|---|---|\n",
                  experiments::split_label().c_str(), max_windows, experiments::split_args().c_str(), gts.size(), W, kDim, so.w_penetration,
                  so.w_contact, so.contact_distance, 1000 * kPenetrationTolerance, 100 * kContactDistance);
    std::string md = head;
    std::string csv = "method,mpjpe_mm,acc_err,non_collision,contact,penetration_mm,seconds\n";
    for (int r = 0; r < kRows; ++r) {
      const SceneMetrics& x = rows[r];
      if (x.n == 0) continue;
      char line[400];
      std::snprintf(line, sizeof line, "| %s | %.2f | %.2f | %.3f | %.3f | %.2f | %.3f |\n", names[r], x.mpjpe / x.n, x.acc / x.n,
                    x.non_collision / x.n, x.contact / x.n, x.depth_mm / x.n, x.seconds / x.n);
      md += line;
      std::snprintf(line, sizeof line, "%s,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", names[r], x.mpjpe / x.n, x.acc / x.n, x.non_collision / x.n,
                    x.contact / x.n, x.depth_mm / x.n, x.seconds / x.n);
      csv += line;
    }
    const SceneMetrics &truth = rows[0], &without = rows[3], &with = rows[5];
    auto mean = [](const SceneMetrics& m, double SceneMetrics::*f) { return m.*f / m.n; };
    char verdict[1200];
    std::snprintf(verdict, sizeof verdict,
                  "\nFloors (fit2d, NRMF + scene term against NRMF without it): non-collision %.3f (>= 0.98: %s), mean "
                  "penetration %.2f mm (<= 5: %s), MPJPE %+.1f %% (<= +2 %%: %s), contact %.3f against the ground truth's %.3f "
                  "(at least truth - 0.05: %s); the scene term adds %.0f %% to fit2d's time (< 30 %%: %s). Reading a 256^3 PROX "
                  "grid: %.3f s (< 0.5 s: %s); the %d^3 grids here took %.3f s each.\n",
                  mean(with, &SceneMetrics::non_collision), mean(with, &SceneMetrics::non_collision) >= 0.98 ? "met" : "missed",
                  mean(with, &SceneMetrics::depth_mm), mean(with, &SceneMetrics::depth_mm) <= 5 ? "met" : "missed",
                  100 * (mean(with, &SceneMetrics::mpjpe) / mean(without, &SceneMetrics::mpjpe) - 1),
                  mean(with, &SceneMetrics::mpjpe) <= 1.02 * mean(without, &SceneMetrics::mpjpe) ? "met" : "missed",
                  mean(with, &SceneMetrics::contact), mean(truth, &SceneMetrics::contact),
                  mean(with, &SceneMetrics::contact) >= mean(truth, &SceneMetrics::contact) - 0.05 ? "met" : "missed",
                  100 * (mean(with, &SceneMetrics::seconds) / mean(without, &SceneMetrics::seconds) - 1),
                  mean(with, &SceneMetrics::seconds) < 1.3 * mean(without, &SceneMetrics::seconds) ? "met" : "missed", read256,
                  read256 < 0.5 ? "met" : "missed", kDim, read_seconds / std::max<size_t>(1, gts.size()));
    md += verdict;
    fs::create_directories(out_dir);
    md += experiments::tuning_note("scene");
    io::write_file_atomic(out_dir + "/summary.md", md);
    io::write_file_atomic(out_dir + "/metrics.csv", csv);
    io::write_file_atomic(out_dir + "/config.json", nlohmann::json({{"windows", gts.size()},
                                                                    {"frames", W},
                                                                    {"grid", kDim},
                                                                    {"w_penetration", so.w_penetration},
                                                                    {"w_contact", so.w_contact},
                                                                    {"contact_distance", so.contact_distance},
                                                                    {"data", data}})
                                                            .dump(2) +
                                                        "\n");
    std::fputs(md.c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scene_experiment: error: %s\n", e.what());
    return 1;
  }
}
