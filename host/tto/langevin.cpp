// langevin_sample (langevin.hpp): the windows' canonical frames are taken again before every step,
// since a sample moves by decimetres at the first levels.
#include "host/tto/langevin.hpp"

#include <cmath>
#include <random>

#include "kernels/error.hpp"
#include "kernels/priors/trajectory_field.hpp"

namespace nrmf::tto {

void langevin_sample(const Model& model, const FieldSet& fields, std::vector<Eigen::Vector3d>& p, int T, const std::vector<double>& clamp,
                     const LangevinOptions& o, uint64_t seed) {
  const TrajectoryField& field = model.trajectory;
  if (field.empty() || !fields.trajectory) throw Error("Langevin sampling needs a model with a trajectory field (/trajectory_field)");
  const int J = field.joints();
  if (T < field.length) throw Error("Langevin sampling needs at least " + std::to_string(field.length) + " frames");
  if (p.size() != size_t(T) * J) throw Error("Langevin sampling: the start does not hold frames x 22 positions");
  if (!clamp.empty() && clamp.size() != p.size()) throw Error("Langevin sampling: the clamp mask does not match the positions");
  const std::vector<Eigen::Vector3d> given = p;
  TrajectoryFieldEvaluator e(field, fields.trajectory.get());
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::vector<Eigen::Vector3d> grad(p.size());
  const double c = double(o.stride) / field.length;
  // One step; noise 0 for the noise-free ones.
  auto step = [&](double noise) {
    const auto windows = trajectory_windows(field, p.data(), T, o.stride);
    std::fill(grad.begin(), grad.end(), Eigen::Vector3d::Zero());
    // w = c: the gradient of sum c D f^2 / 2, so that eta grad E = step times it.
    e.cost(windows, p.data(), c, grad.data());
    for (size_t i = 0; i < p.size(); ++i) {
      if (!clamp.empty() && clamp[i] != 0) continue;
      p[i] += noise > 0 ? Eigen::Vector3d(-o.step * grad[i] + noise * Eigen::Vector3d(g(rng), g(rng), g(rng)))
                        : Eigen::Vector3d(-o.step * grad[i]);
    }
  };
  for (int level = 0; level < o.levels; ++level) {
    const double u = o.levels > 1 ? double(level) / (o.levels - 1) : 1.0;
    const double sigma = o.sigma_start * std::pow(o.sigma_end / o.sigma_start, u);
    for (int s = 0; s < o.steps; ++s) step(sigma * std::sqrt(2 * o.step));
  }
  // The last level's noise taken off: a final run of noise-free steps at the smallest level.
  for (int s = 0; s < o.steps; ++s) step(0);
  for (size_t i = 0; i < p.size(); ++i)
    if (!clamp.empty() && clamp[i] != 0) p[i] = given[i];
}

void score_fill(const WindowDenoiser& d, const WindowPrior& prior, std::vector<Eigen::Vector3d>& p, int T, const std::vector<double>& known,
                double known_sigma, const ScoreFillOptions& o, uint64_t seed) {
  if (d.empty()) throw Error("the score fill needs a model with a window denoiser (/window_denoiser)");
  if (T < d.length) throw Error("the score fill needs at least " + std::to_string(d.length) + " frames");
  if (p.size() != size_t(T) * d.joints || known.size() != p.size()) throw Error("score fill: the positions and the mask disagree in size");
  const std::vector<Eigen::Vector3d> given = p;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  auto noise = [&] { return Eigen::Vector3d(g(rng), g(rng), g(rng)); };
  auto level_sigma = [&](int level) {
    const double u = o.levels > 1 ? double(level) / (o.levels - 1) : 1.0;
    return o.sigma_start * std::pow(o.sigma_end / o.sigma_start, u);
  };
  // x at noise sigma: the known entries given under fresh noise up to sigma, the unknown ones
  // unknown(i); in index order, one stream of draws for both rules.
  auto at_level = [&](std::vector<Eigen::Vector3d>& x, double sigma, auto unknown) {
    const double top_up = std::sqrt(std::max(0.0, sigma * sigma - known_sigma * known_sigma));
    for (size_t i = 0; i < p.size(); ++i) x[i] = known[i] != 0 ? Eigen::Vector3d(given[i] + top_up * noise()) : unknown(i);
  };
  if (o.rule == ScoreFillOptions::Rule::ReverseSde) {
    // x: the state at the current level; the start is p under the first level's noise.
    std::vector<Eigen::Vector3d> x = p, clean = p;
    for (size_t i = 0; i < p.size(); ++i)
      if (known[i] == 0) x[i] += o.sigma_start * noise();
    for (int level = 0; level < o.levels; ++level) {
      const double sigma = level_sigma(level), next = level + 1 < o.levels ? level_sigma(level + 1) : 0.0;
      at_level(x, sigma, [&](size_t i) { return x[i]; });
      const std::vector<Eigen::Vector3d> D = window_denoiser_filter(d, prior, x, clean, T, std::max(sigma, known_sigma), o.stride);
      // The fresh noise scaled by renoise at the first level, falling to 1 at the last in log sigma.
      const double u = o.levels > 1 ? 1.0 - double(level) / (o.levels - 1) : 0.0;
      const double keep = next / sigma, fresh = (1 + (o.renoise - 1) * u) * std::sqrt(std::max(0.0, sigma * sigma - next * next));
      for (size_t i = 0; i < p.size(); ++i) {
        if (known[i] != 0) continue;
        clean[i] = D[i];
        x[i] = level + 1 < o.levels ? Eigen::Vector3d(D[i] + keep * keep * (x[i] - D[i]) + fresh * noise()) : D[i];
      }
    }
    for (size_t i = 0; i < p.size(); ++i)
      if (known[i] == 0) p[i] = x[i];
    return;
  }
  std::vector<Eigen::Vector3d> x(p.size());
  for (int level = 0; level < o.levels; ++level) {
    const double sigma = level_sigma(level);
    for (int s = 0; s < o.steps; ++s) {
      at_level(x, sigma, [&](size_t i) { return Eigen::Vector3d(p[i] + o.renoise * sigma * noise()); });
      // Framed on the estimate, not the noisy copy: a noisy hip vector would turn the windows.
      const std::vector<Eigen::Vector3d> D = window_denoiser_filter(d, prior, x, p, T, std::max(sigma, known_sigma), o.stride);
      for (size_t i = 0; i < p.size(); ++i)
        if (known[i] == 0) p[i] = D[i];
    }
  }
}

}  // namespace nrmf::tto
