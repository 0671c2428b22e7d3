// Experiment: generation: seed sets (5 by default) of COUNT motions of 120 frames from
// random plausible states or training frames, by
// the RMF-Integrator with projection (with its stop at the pose boundary, and without it or with
// a gentle pose step as ablations), the same integrator without projection, and a random walk
// in rotation space (each joint a Brownian rotation). Metrics on root-relative joint positions:
// mean joint acceleration (m/s^2) against the validation split's, diversity (APD: mean distance
// between the motions' poses at the same frame, m), FID between the per-frame pose feature
// distributions (66-D, root-relative) of generated and validation frames, and the mean pose field
// value, pooled and per seed set (the sets' spread is the sampling noise of a comparison).
// Reference row: 120-frame windows of training trials, as FID's floor for motion like the data.
// Usage: build/generate_experiment [COUNT] [DATA_DIR] [RESULTS_DIR] [seeds=N alpha=X ...]
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>

#include "experiment_support.hpp"
#include "host/model/backend.hpp"
#include "host/dataset/dataset.hpp"
#include "host/model/scoring.hpp"
#include "host/io/text_file.hpp"
#include "host/tto/generate.hpp"

using namespace nrmf;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {

constexpr int J = kCanonicalJoints;

// Root-relative positions, one 66-vector per frame.
std::vector<Eigen::VectorXd> features(const Motion& m) {
  const auto P = m.joint_positions();
  std::vector<Eigen::VectorXd> out;
  for (int t = 0; t < m.frames; ++t) {
    Eigen::VectorXd f(3 * J);
    const Eigen::Matrix3d R0 = so3::matrix_from_quat(m.rotation(t, 0)).transpose();
    for (int j = 0; j < J; ++j) f.segment<3>(3 * j) = R0 * (P[size_t(t) * J + j] - P[size_t(t) * J]);
    out.push_back(f);
  }
  return out;
}

double mean_acceleration(const std::vector<Eigen::VectorXd>& f, int T) {
  double s = 0;
  int n = 0;
  for (size_t c = 0; c + T <= f.size(); c += T)
    for (int t = 1; t + 1 < T; ++t) {
      const Eigen::VectorXd a = (f[c + t + 1] - 2 * f[c + t] + f[c + t - 1]) * 900.0;
      for (int j = 0; j < J; ++j) s += a.segment<3>(3 * j).norm(), ++n;
    }
  return n ? s / n : 0;
}

// The "looks human" measures on world joints: frames with a foot joint within 5 cm of the
// floor y = 0, frames with the torso (pelvis to neck) within 30 degrees of upright, and the mean
// horizontal root speed.
struct Human {
  double foot = 0, upright = 0, speed = 0;
  long frames = 0, motions = 0;
  void add(const Motion& m) {
    const auto P = m.joint_positions();
    for (int t = 0; t < m.frames; ++t) {
      const Vector3d* p = &P[size_t(t) * J];
      foot += std::min({p[7].y(), p[8].y(), p[10].y(), p[11].y()}) <= 0.05;
      const Vector3d torso = p[12] - p[0];
      upright += torso.normalized().y() >= std::cos(30 * M_PI / 180);
      const Vector3d step = t > 0 ? Vector3d(p[0] - P[size_t(t - 1) * J]) : Vector3d::Zero();
      speed += Eigen::Vector2d(step.x(), step.z()).norm() * m.fps / std::max(1, m.frames - 1);
    }
    frames += m.frames;
    ++motions;
    // Steps: a foot is down where its ankle or toe is within 5 cm of the floor and its toe moves
    // slower than 0.6 m/s; the frames with one foot down, left or right, taken in order, and the
    // number of times the supporting foot changes. A motion travels when its pelvis ends 0.5 m or
    // more from where it began (horizontally); it walks when the support changes twice or more.
    int changes = 0, last = -1;
    for (int t = 1; t < m.frames; ++t) {
      const Vector3d* p = &P[size_t(t) * J];
      const Vector3d* q = &P[size_t(t - 1) * J];
      auto down = [&](int ankle, int toe) {
        const Vector3d v = (p[toe] - q[toe]) * m.fps;
        return std::min(p[ankle].y(), p[toe].y()) <= 0.05 && Eigen::Vector2d(v.x(), v.z()).norm() < 0.6;
      };
      const bool left = down(7, 10), right = down(8, 11);
      if (left == right) continue;
      const int side = left ? 0 : 1;
      changes += last >= 0 && side != last;
      last = side;
    }
    const Vector3d shift = P[size_t(m.frames - 1) * J] - P[0];
    if (Eigen::Vector2d(shift.x(), shift.z()).norm() >= 0.5) ++travelling, walking += changes >= 2;
  }
  long travelling = 0, walking = 0;
  double walking_share() const { return travelling ? double(walking) / double(travelling) : 0; }
  double foot_share() const { return frames ? foot / frames : 0; }
  double upright_share() const { return frames ? upright / frames : 0; }
  double mean_speed() const { return motions ? speed / motions : 0; }
};

// Mean and standard error of a few per-seed-set values.
struct Spread {
  double mean = 0, error = 0;
};
Spread spread(const std::vector<double>& v) {
  Spread s;
  for (double x : v) s.mean += x / double(v.size());
  if (v.size() < 2) return s;
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.error = std::sqrt(ss / double(v.size() - 1) / double(v.size()));
  return s;
}

Eigen::MatrixXd sqrtm_psd(const Eigen::MatrixXd& A) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  return es.eigenvectors() * es.eigenvalues().cwiseMax(0).cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
}

// FID's two parts: the squared distance of the means and the covariances' term; spread_a and
// spread_b are the covariances' traces (the features' total variance).
struct Fid {
  double mean = 0, covariance = 0, spread_a = 0, spread_b = 0;
  double total() const { return mean + covariance; }
};

Fid fid_parts(const std::vector<Eigen::VectorXd>& a, const std::vector<Eigen::VectorXd>& b) {
  auto stats = [](const std::vector<Eigen::VectorXd>& x, Eigen::VectorXd& mu, Eigen::MatrixXd& cov) {
    mu = Eigen::VectorXd::Zero(x[0].size());
    for (const auto& v : x) mu += v;
    mu /= double(x.size());
    cov = Eigen::MatrixXd::Zero(mu.size(), mu.size());
    for (const auto& v : x) cov += (v - mu) * (v - mu).transpose();
    cov /= double(x.size() - 1);
  };
  Eigen::VectorXd ma, mb;
  Eigen::MatrixXd ca, cb;
  stats(a, ma, ca);
  stats(b, mb, cb);
  const Eigen::MatrixXd sa = sqrtm_psd(ca);
  return {(ma - mb).squaredNorm(), (ca + cb - 2 * sqrtm_psd(sa * cb * sa)).trace(), ca.trace(), cb.trace()};
}

double fid(const std::vector<Eigen::VectorXd>& a, const std::vector<Eigen::VectorXd>& b) { return fid_parts(a, b).total(); }

double apd(const std::vector<std::vector<Eigen::VectorXd>>& motions, int T) {
  double s = 0;
  long n = 0;
  for (size_t i = 0; i < motions.size(); ++i)
    for (size_t k = i + 1; k < motions.size(); ++k)
      for (int t = 0; t < T; ++t) s += (motions[i][t] - motions[k][t]).norm() / std::sqrt(double(J)), ++n;
  return n ? s / double(n) : 0;
}

Motion random_walk(const Model& model, int T, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  Motion m;
  m.skeleton = model.skeleton;
  m.frames = T;
  m.root.assign(T, Vector3d(0, 0.95, 0));
  m.local.assign(size_t(T) * J, Quatd::identity());
  std::vector<Vector3d> w(J, Vector3d::Zero());
  for (int t = 1; t < T; ++t)
    for (int j = 1; j < J; ++j) {
      w[j] += Vector3d(n(rng), n(rng), n(rng)) * 0.5;  // rad/s per frame of noise
      m.rotation(t, j) = so3::canonical_hemisphere(so3::plus(m.rotation(t - 1, j), Vector3d(w[j] / 30.0)));
    }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  const int count = argc > 1 ? std::atoi(argv[1]) : 64;
  const std::string data = experiments::data_dir_arg(argc, argv, 2);
  const std::string out_dir = experiments::arg_or(argc, argv, 3, "results/generate");
  tto::GenerateOptions tuned;
  int seeds = 5;
  int only = -1;  // only=N: that method's row alone (a weight search's quick run)
  if (!experiments::apply_overrides(argc, argv, 4, "generate_experiment",
                                    {{"start_from_prior", [&](double x) { tuned.start_from_prior = x != 0; }},
                                     {"start_prior_scale", [&](double x) { tuned.start_prior_scale = x; }},
                                     {"start_speed", [&](double x) { tuned.start_speed = x; }},
                                     {"stop_at_pose_boundary", [&](double x) { tuned.integrator.stop_at_pose_boundary = x != 0; }},
                                     {"alpha", [&](double x) { tuned.integrator.projection.alpha = x; }},
                                     {"seeds", [&](double x) { seeds = std::max(1, int(x)); }},
                                     {"only", [&](double x) { only = int(x); }},
                                     {"langevin_step", [&](double x) { tuned.langevin.step = x; }},
                                     {"langevin_levels", [&](double x) { tuned.langevin.levels = int(x); }},
                                     {"langevin_steps", [&](double x) { tuned.langevin.steps = int(x); }},
                                     {"langevin_sigma_start", [&](double x) { tuned.langevin.sigma_start = x; }},
                                     {"langevin_sigma_end", [&](double x) { tuned.langevin.sigma_end = x; }},
                                     {"langevin_stride", [&](double x) { tuned.langevin.stride = int(x); }},
                                     {"langevin_fit_smooth", [&](double x) { tuned.langevin_fit_smooth = x; }},
                                     {"score_levels", [&](double x) { tuned.score.levels = int(x); }},
                                     {"score_steps", [&](double x) { tuned.score.steps = int(x); }},
                                     {"score_sigma_start", [&](double x) { tuned.score.sigma_start = x; }},
                                     {"score_sigma_end", [&](double x) { tuned.score.sigma_end = x; }},
                                     {"score_renoise", [&](double x) { tuned.score.renoise = x; }},
                                     {"score_stride", [&](double x) { tuned.score.stride = int(x); }},
                                     {"score_polish", [&](double x) { tuned.score_polish = x; }},
                                     {"score_polish_passes", [&](double x) { tuned.score_polish_passes = int(x); }}}))
    return 2;
  const int T = 120;
  try {
    const Model model = load_model(experiments::model_path());
    const FieldSet fields = cpu_field_set(model);
    const auto trials = experiments::evaluation_trials(data);
    std::vector<Eigen::VectorXd> val;
    std::vector<Eigen::VectorXd> val_windows;
    Human data_human;
    for (const auto& t : trials) {
      if (t.part != experiments::evaluation().part) continue;
      const auto f = features(t.imported.motion);
      val.insert(val.end(), f.begin(), f.end());
      if (t.imported.motion.frames >= T) {
        val_windows.insert(val_windows.end(), f.begin(), f.begin() + T);
        Motion first = t.imported.motion;
        first.frames = T;
        first.root.resize(T);
        first.local.resize(size_t(T) * J);
        data_human.add(first);
      }
    }
    std::string md =
        "# Generation" + std::string(experiments::evaluation().split == Split::Trials ? "" : " (" + experiments::split_label() + ")") +
        "\n\nCommand: `build/generate_experiment " + std::to_string(count) + experiments::split_args() + "`. " + std::to_string(seeds) +
        " seed sets of " + std::to_string(count) + " motions of " + std::to_string(T) +
        " frames per method (every set draws other starts; FID is that of the pooled motions, and per set as mean ± standard error "
        "over the sets, which shows how much of a difference is sampling noise); " +
        experiments::held_out_name() + " reference: every " + experiments::held_out_name() +
        " frame (FID) and the first 120 frames of each " + experiments::held_out_name() +
        " trial (acceleration, floor, upright, root speed). Features: root-relative joint positions in the root "
        "frame. On the floor: a foot joint (ankle or toe) within 5 cm of y = 0; upright: pelvis to neck within 30 degrees of +Y; "
        "root speed: the mean horizontal speed of the pelvis.\n\n"
        "| method | mean joint accel (m/s^2) | APD (m) | FID | FID per set | mean pose f | on the floor (% frames) | upright (% frames) | "
        "root speed (m/s) | seconds per motion |\n|---|---|---|---|---|---|---|---|---|---|\n";
    char line[1024];
    std::snprintf(line, sizeof line, "| %s data | %.2f | | 0 | | | %.1f | %.1f | %.2f | |\n", experiments::held_out_name().c_str(),
                  mean_acceleration(val_windows, T), 100 * data_human.foot_share(), 100 * data_human.upright_share(),
                  data_human.mean_speed());
    md += line;
    std::string csv = "method,mean_accel,apd,fid,fid_per_set_mean,fid_per_set_error,mean_pose_f,seconds,variance_ratio,accel_ratio\n";
    const double data_accel = mean_acceleration(val_windows, T);
    const char* names[] = {"NRMF (projected integrator)",
                           "NRMF without the stop at the pose boundary",
                           "integrator without projection",
                           "random walk",
                           "NRMF from a training state (`generate --from`)",
                           "integrator without projection, from the same training states",
                           "NRMF without the standing constraints (root held, no upright torso, no supporting leg)",
                           "NRMF from a training state without the stop at the pose boundary",
                           "NRMF with the stop and a gentle pose step (alpha 0.17)",
                           "the trajectory field, annealed Langevin (`generate --sampler langevin`)",
                           "the trajectory field, annealed Langevin from a training state",
                           "the window denoiser, annealed sampling (`generate --sampler score`)",
                           "the window denoiser, annealed sampling from a training state",
                           "the window denoiser, annealed sampling, without the floor placement (the sample's own root)"};
    constexpr int kMethods = 14;
    // Seeded rows: motion k continues a frame of a training trial (never validation), the same
    // frame for the projected and the unprojected rollout.
    std::vector<const Motion*> train_motions, train_windows;
    for (const auto& t : trials) {
      if (t.part == Part::Train && t.imported.motion.frames >= 3) train_motions.push_back(&t.imported.motion);
      if (t.part == Part::Train && t.imported.motion.frames >= T) train_windows.push_back(&t.imported.motion);
    }
    {
      std::vector<Eigen::VectorXd> all;
      std::vector<double> per_set;
      for (int s = 0; s < seeds; ++s) {
        std::vector<Eigen::VectorXd> this_seed;
        for (int k = 0; k < count; ++k) {
          std::mt19937_64 pick(5000 + uint64_t(s) * 100003 + uint64_t(k));
          const Motion& from = *train_windows[pick() % train_windows.size()];
          const auto f = features(from);
          const size_t t0 = pick() % uint64_t(from.frames - T + 1);
          this_seed.insert(this_seed.end(), f.begin() + long(t0), f.begin() + long(t0) + T);
        }
        per_set.push_back(fid(this_seed, val));
        all.insert(all.end(), this_seed.begin(), this_seed.end());
      }
      const Spread sp = spread(per_set);
      std::snprintf(line, sizeof line, "| training data (120-frame windows of training trials) | %.2f | | %.3f | %.3f ± %.3f | | | | | |\n",
                    mean_acceleration(all, T), fid(all, val), sp.mean, sp.error);
      md += line;
    }
    double fids[kMethods] = {}, accels[kMethods] = {};
    Fid parts[kMethods];
    std::vector<double> seed_fids[kMethods];
    Human humans[kMethods];
    for (int method = 0; method < kMethods; ++method) {
      if ((only >= 0 && method != only) || ((method == 9 || method == 10) && model.trajectory.empty()) ||
          (method >= 11 && model.window_denoiser.empty()))
        continue;
      const char* name = names[method];
      std::vector<std::vector<Eigen::VectorXd>> motions;
      std::vector<Eigen::VectorXd> all;
      double f_sum = 0, seconds = 0;
      for (int s = 0; s < seeds; ++s) {
        std::vector<Eigen::VectorXd> this_seed;
        for (int k = 0; k < count; ++k) {
          // Seed set s draws other starts; set 0 is the one earlier sessions measured alone.
          const uint64_t key = uint64_t(s) * 100003 + uint64_t(k);
          const auto t0 = std::chrono::steady_clock::now();
          tto::GenerateOptions go = tuned;
          go.project = method != 2 && method != 5;
          if (method == 6) go.max_tilt = 0, go.min_leg = 0, go.ground = false;
          if (method == 1 || method == 7) go.integrator.stop_at_pose_boundary = false;
          if (method == 8) go.integrator.projection.alpha = 0.17;
          if (method == 9 || method == 10) go.sampler = tto::Sampler::Langevin;
          if (method >= 11) go.sampler = tto::Sampler::Score;
          if (method == 13) go.ground = false;
          if (method == 4 || method == 5 || method == 7 || method == 10 || method == 12) {
            std::mt19937_64 pick(9000 + key);
            const Motion& from = *train_motions[pick() % train_motions.size()];
            tto::start_from_frame(from, int(pick() % uint64_t(from.frames - 1)), go);
          }
          const Motion m = method == 3 ? random_walk(model, T, 77 + key) : tto::generate_motion(model, fields, T, 1000 + key, go);
          seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          const auto sc = score_motion(model, fields, m);
          for (float v : sc.pose) f_sum += v / sc.pose.size();
          humans[method].add(m);
          motions.push_back(features(m));
          this_seed.insert(this_seed.end(), motions.back().begin(), motions.back().end());
        }
        seed_fids[method].push_back(fid(this_seed, val));
        all.insert(all.end(), this_seed.begin(), this_seed.end());
      }
      const int n = count * seeds;
      parts[method] = fid_parts(all, val);
      fids[method] = parts[method].total();
      accels[method] = mean_acceleration(all, T);
      const Spread sp = spread(seed_fids[method]);
      const double diversity = apd(motions, T);  // all pairs of the pooled motions: computed once
      std::snprintf(line, sizeof line, "| %s | %.2f | %.3f | %.3f | %.3f ± %.3f | %.4f | %.1f | %.1f | %.2f | %.3f |\n", name,
                    accels[method], diversity, fids[method], sp.mean, sp.error, f_sum / n, 100 * humans[method].foot_share(),
                    100 * humans[method].upright_share(), humans[method].mean_speed(), seconds / n);
      md += line;
      // The generated frames' total variance and joint acceleration as shares of the held-out data's.
      std::snprintf(line, sizeof line, "%s,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f,%.4f,%.4f,%.4f\n", name, accels[method], diversity, fids[method],
                    sp.mean, sp.error, f_sum / n, seconds / n, parts[method].spread_a / parts[method].spread_b,
                    accels[method] / data_accel);
      csv += line;
    }
    // The trajectory-fields issue's floors, for each windowed sampler from random starts.
    for (const auto& [k, what] : {std::pair<int, const char*>{9, "The trajectory field's floors (annealed Langevin, random starts)"},
                                  std::pair<int, const char*>{11, "The window denoiser's floors (annealed sampling, random starts)"},
                                  std::pair<int, const char*>{13, "The same without the floor placement"}}) {
      if (humans[k].frames == 0) continue;
      const double ratio = accels[k] / data_accel;
      const double spread_ratio = parts[k].spread_a / parts[k].spread_b, speed_ratio = humans[k].mean_speed() / data_human.mean_speed();
      std::snprintf(line, sizeof line,
                    "\n%s: FID %.3f (floor 0.25: %s); the generated "
                    "frames' variance %.2fx the data's (floor within 1.3x: %s); mean joint acceleration %.2f m/s^2, %.0f %% of the "
                    "data's (floor within 25 %%: %s); root speed %.2f m/s, %.2fx the data's (floor 0.5x: %s); the support "
                    "alternating between the feet in %ld of the %ld motions that travel 0.5 m or more (floor half: %s; the %s "
                    "data's windows %ld of %ld).\n",
                    what, fids[k], fids[k] <= 0.25 ? "met" : "missed", spread_ratio,
                    spread_ratio <= 1.3 && spread_ratio >= 1 / 1.3 ? "met" : "missed", accels[k], 100 * ratio,
                    std::abs(ratio - 1) <= 0.25 ? "met" : "missed", humans[k].mean_speed(), speed_ratio,
                    speed_ratio >= 0.5 ? "met" : "missed", humans[k].walking, humans[k].travelling,
                    humans[k].travelling > 0 && humans[k].walking_share() >= 0.5 ? "met" : "missed", experiments::held_out_name().c_str(),
                    data_human.walking, data_human.travelling);
      md += line;
    }
    if (only < 0) {
      // The generation floor, on both starts: FID of the projected rollout below the unprojected one's,
      // pooled over the seed sets, with the per-set differences' mean and standard error to show whether
      // the gap is larger than the sampling noise.
      auto floor = [&](const char* what, int projected, int plain) {
        std::vector<double> d;
        int held = 0;
        for (int s = 0; s < seeds; ++s) d.push_back(seed_fids[projected][s] - seed_fids[plain][s]), held += d.back() < 0;
        const Spread sp = spread(d);
        std::snprintf(
            line, sizeof line, "%s %.3f vs %.3f (%s; per set of %d motions the difference is %+.3f ± %.3f, below zero in %d of %d sets)",
            what, fids[projected], fids[plain], fids[projected] < fids[plain] ? "met" : "missed", count, sp.mean, sp.error, held, seeds);
        return std::string(line);
      };
      md += "\nIssue 14 floor (FID below the unprojected rollout's, pooled over the " + std::to_string(seeds) +
            " seed sets): " + floor("random starts", 0, 2) + "; " + floor("training-state starts", 4, 5) + ".\n";
      std::snprintf(line, sizeof line,
                    "\nThe stop at the pose boundary (a joint's velocity loses its part out of the pose set): joint accelerations "
                    "from random starts %.2f m/s^2 with it against %.2f without, from training states %.2f against %.2f (data "
                    "%.2f); FID %.3f against %.3f and %.3f against %.3f.\n",
                    accels[0], accels[1], accels[4], accels[7], mean_acceleration(val_windows, T), fids[0], fids[1], fids[4], fids[7]);
      md += line;
      std::snprintf(line, sizeof line,
                    "\nWhat FID measures here: for NRMF from random starts %.3f of its %.3f is the means' distance and %.3f the "
                    "covariances' term; the generated frames' total variance is %.2f m^2 against the %s frames' %.2f (from "
                    "training states %.2f, unprojected %.2f). The generated motions spread over far more poses than the data holds, "
                    "which a distance field, zero on the whole plausible set, does not tell apart.\n",
                    parts[0].mean, parts[0].total(), parts[0].covariance, parts[0].spread_a, experiments::held_out_name().c_str(),
                    parts[0].spread_b, parts[4].spread_a, parts[5].spread_a);
      md += line;
      // The floor for what `nrmf generate` writes (random starts).
      const Human& h = humans[0];
      const double data_acc = mean_acceleration(val_windows, T), ratio = accels[0] / data_acc;
      std::snprintf(line, sizeof line,
                    "\nIssue 19 floors (NRMF, random starts): a foot on the floor in %.1f %% of frames (floor 90 %%: %s); upright in "
                    "%.1f %% (floor 95 %%: %s); root speed %.2f m/s (moving, floor 0.1 m/s: %s); mean joint acceleration %.2f m/s^2, "
                    "%.0f %% of the data's %.2f (floor within 25 %%: %s).\n",
                    100 * h.foot_share(), h.foot_share() >= 0.9 ? "met" : "missed", 100 * h.upright_share(),
                    h.upright_share() >= 0.95 ? "met" : "missed", h.mean_speed(), h.mean_speed() >= 0.1 ? "met" : "missed", accels[0],
                    100 * ratio, data_acc, std::abs(ratio - 1) <= 0.25 ? "met" : "missed");
      md += line;
    }
    fs::create_directories(out_dir);
    md += experiments::tuning_note("generate");
    io::write_file_atomic(out_dir + "/summary.md", md);
    io::write_file_atomic(out_dir + "/metrics.csv", csv);
    io::write_file_atomic(out_dir + "/config.json",
                          nlohmann::json({{"count", count}, {"seeds", seeds}, {"frames", T}, {"data", data}}).dump(2) + "\n");
    std::fputs(md.c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "generate_experiment: error: %s\n", e.what());
    return 1;
  }
}
