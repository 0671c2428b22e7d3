// train_trajectory_field (trajectory_training.hpp): the clean windows once, each step's noisy
// windows drawn from (seed, step, row) alone, so the batch does not depend on the thread count.
#include "host/training/trajectory_training.hpp"

#include <cmath>
#include <random>

#include "host/priors/window_prior.hpp"
#include "kernels/error.hpp"

namespace nrmf {

// The joint each joint becomes in the mirror image: left and right swapped by name.
std::vector<int> mirror_joints(const Skeleton& s) {
  std::vector<int> m(size_t(s.size()));
  for (int j = 0; j < s.size(); ++j) {
    std::string n = s.names[size_t(j)];
    if (n.rfind("left_", 0) == 0)
      n = "right_" + n.substr(5);
    else if (n.rfind("right_", 0) == 0)
      n = "left_" + n.substr(6);
    m[size_t(j)] = s.index_of(n);
    if (m[size_t(j)] < 0) throw Error("mirror image: the skeleton has no mirror of joint " + s.names[size_t(j)]);
  }
  return m;
}

namespace {

uint64_t mix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace

TrajectoryField train_trajectory_field(const std::vector<Trial>& trials, bool with_held_out, const TrajectoryTrainOptions& o,
                                       TrajectoryTrainReport* report, const std::function<void(int, int, double, double)>& progress) {
  const Skeleton& body = canonical_body();
  const int L = o.length, J = body.size(), D = 3 * L * J;
  if (L < 2) throw Error("trajectory field: windows need at least 2 frames");
  TrajectoryField field;
  field.length = L;
  const std::vector<int> mirror = mirror_joints(body);
  std::vector<float> clean;
  for_each_training_window(trials, with_held_out, L, o.stride, [&](const std::vector<Eigen::Vector3d>& pos, const WindowFrame& f) {
    const size_t at = clean.size();
    clean.resize(at + size_t(D) * (o.mirror ? 2 : 1));
    trajectory_features(L, J, f, pos.data(), &clean[at]);
    if (!o.mirror) return;
    // x -> -x with left and right swapped keeps the canonical frame: the mirrored hips still
    // point along +x.
    float* mirrored = &clean[at + size_t(D)];
    for (int j = 0; j < J; ++j)
      for (int k = 0; k < 3 * L; ++k) {
        const float v = clean[at + size_t(mirror[size_t(j)]) * 3 * L + size_t(k)];
        mirrored[size_t(j) * 3 * L + size_t(k)] = k % 3 == 0 ? -v : v;
      }
  });
  const long n = long(clean.size() / size_t(D));
  if (n == 0) {
    if (report) *report = TrajectoryTrainReport{};
    return TrajectoryField{};
  }
  std::vector<int> parents(body.parents.begin(), body.parents.end());
  field.net = mlp::FieldNet::create(trajectory_field_spec(L, parents), o.train.seed);
  set_normalisation(field.net, clean, n);
  if (o.start && !(o.start->length == L && o.start->net.spec == field.net.spec))
    throw Error("trajectory field: the field to continue from has another window length or architecture");
  const TrainConfig& cfg = o.train;
  const double log_lo = std::log(o.sigma_min), log_hi = std::log(o.sigma_max);
  // The inputs the net sees are noisy too: each coordinate's scale takes the noise's mean square
  // (log-uniform sigma: (b^2 - a^2) / 2 ln(b / a)) in the noisy rows' share, so a coordinate the
  // clean windows hardly move is not blown up by the noise.
  const double noise_var = (o.sigma_max * o.sigma_max - o.sigma_min * o.sigma_min) / (2 * (log_hi - log_lo)) * cfg.batch_noisy /
                           double(cfg.batch_noisy + cfg.batch_clean);
  for (float& s : field.net.input_scale) s = float(std::sqrt(double(s) * s + noise_var));
  if (o.start) field.net = o.start->net;
  constexpr int kCosines = 4;
  const BatchFiller fill = [&](int step, int row0, int row1, float* x, float* target, float* displacement) {
#pragma omp parallel for schedule(static)
    for (int i = row0; i < row1; ++i) {
      std::mt19937_64 rng(mix(mix(cfg.seed ^ 0x7472616Aull) + uint64_t(step)) + uint64_t(i));
      const long r = std::uniform_int_distribution<long>(0, n - 1)(rng);
      float* xi = x + size_t(i - row0) * D;
      std::copy_n(&clean[size_t(r) * D], D, xi);
      if (i >= cfg.batch_noisy) continue;
      std::uniform_real_distribution<double> u(0.0, 1.0);
      std::normal_distribution<double> g(0.0, 1.0);
      const double sigma = std::exp(log_lo + (log_hi - log_lo) * u(rng));
      std::vector<double> d(static_cast<size_t>(D));
      if (u(rng) < o.smooth_share) {
        for (int c = 0; c < 3 * J; ++c) {
          double a[kCosines];
          for (double& v : a) v = g(rng);
          const int j = c / 3, axis = c % 3;
          for (int l = 0; l < L; ++l) {
            double s = 0;
            for (int k = 0; k < kCosines; ++k) s += a[k] * std::cos(M_PI * k * (l + 0.5) / L);
            d[size_t(j) * 3 * L + 3 * l + axis] = s;
          }
        }
      } else {
        for (double& v : d) v = g(rng);
      }
      double ss = 0;
      for (double v : d) ss += v * v;
      // Scaled to RMS sigma exactly, so the target is the perturbation's own distance.
      const double rms = std::sqrt(ss / D), k = rms > 0 ? sigma / rms : 0.0;
      for (int e = 0; e < D; ++e) xi[e] = float(xi[e] + k * d[size_t(e)]);
      if (displacement)
        for (int e = 0; e < D; ++e) displacement[size_t(i - row0) * D + e] = float(k * d[size_t(e)]);
      target[i - row0] = float(sigma);
    }
  };
  const TrainStats st = train_field(field.net, fill, cfg, progress);
  if (report) {
    report->windows = n;
    report->stats = st;
  }
  return field;
}

}  // namespace nrmf
