// Annealed Langevin sampling of joint positions from the trajectory field (docs/method.md
// "Trajectory fields"; the NRMF authors' released code samples its hidden entries this way): at
// each of a geometric ladder of noise levels sigma, steps x <- x - eta grad E + sqrt(2 eta) z with
// E = sum over windows (stride / length) D f^2 / 2 sigma^2 and eta = step sigma^2; clamped entries
// keep their given values. The skeleton is fitted to the sample afterwards (langevin_motion).
#pragma once

#include <cstdint>
#include <vector>

#include "host/model/model.hpp"
#include "kernels/priors/window_denoiser.hpp"
#include "kernels/mlp/field_set.hpp"

namespace nrmf::tto {

struct LangevinOptions {
  // From the field's largest trained noise to a few millimetres (its range, 2 mm to 15 cm).
  int levels = 40, steps = 5;
  double sigma_start = 0.15, sigma_end = 0.005;
  // eta / sigma^2; on the disjoint split's tuning part (16 motions, the first field trained) 0.01, 0.03,
  // 0.1 gave FID 0.350, 0.289, 0.626
  double step = 0.03;
  int stride = 3;  // frames between the windows the energy sums over
};

// Samples from `start` (T x 22 positions, changed in place): clamp (T x 22, nonzero = keep the
// start's value; empty = nothing clamped). Throws nrmf::Error when the model has no trajectory
// field or T is shorter than its window.
void langevin_sample(const Model& model, const FieldSet& fields, std::vector<Eigen::Vector3d>& p, int T, const std::vector<double>& clamp,
                     const LangevinOptions& o, uint64_t seed);

// Annealed in-filling and sampling with the window denoiser (docs/method.md "the score model").
// At each level sigma of a geometric ladder the known entries are given noise up to sigma (they
// carry `known_sigma` already), the windows are denoised at sigma, and the unknown entries move:
// * Denoise: they take the result D, then get fresh noise (`renoise` sigma) for the next pass.
//   D of a denoiser trained by score matching is the posterior mean at that noise, so the fill
//   settles on what the windows hold given the known entries: an estimate, not a sample (its
//   spread collapses; in-filling wants that).
// * ReverseSde: the unknown entries are the noisy state x itself, moved by the reverse-time
//   SDE's Euler-Maruyama step x += (1 - s'^2 / s^2) (D - x) + sqrt(s^2 - s'^2) e to the next
//   level s', the fresh noise scaled by `renoise` at the first level and falling to 1 at the
//   last in log sigma (a spread the averaged windows would lose otherwise); the last level ends on
//   D. A sampler (generation).
// The known entries come back as given.
struct ScoreFillOptions {
  enum class Rule { Denoise, ReverseSde };
  Rule rule = Rule::Denoise;
  // Defaults: hidden joints in denoise (DenoiseOptions::score_fill_hidden).
  int levels = 12, steps = 12;                  // steps: passes at each level (Denoise)
  double sigma_start = 0.15, sigma_end = 0.02;  // the shipped denoiser's trained range is 5 mm to 15 cm
  // Denoise: the unknown entries' fresh noise as a share of sigma (0: 102 against 102 mm at 12 x 6);
  // ReverseSde: the first level's noise scale.
  double renoise = 1.0;
  int stride = 3;  // frames between the windows denoised
};

// p: T x joints (changed in place); known: T x joints, nonzero = given (p holds it). Throws
// nrmf::Error when the sizes disagree or T is shorter than the denoiser's window.
void score_fill(const WindowDenoiser& d, const WindowPrior& prior, std::vector<Eigen::Vector3d>& p, int T, const std::vector<double>& known,
                double known_sigma, const ScoreFillOptions& o, uint64_t seed);

}  // namespace nrmf::tto
