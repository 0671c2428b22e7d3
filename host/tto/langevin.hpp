// Annealed Langevin sampling of joint positions from the trajectory field (docs/method.md
// "Trajectory fields"; the NRMF authors' released code samples its hidden entries this way): at
// each of a geometric ladder of noise levels sigma, steps x <- x - eta grad E + sqrt(2 eta) z with
// E = sum over windows (stride / length) D f^2 / 2 sigma^2 and eta = step sigma^2; clamped entries
// keep their given values. The skeleton is fitted to the sample afterwards (langevin_motion).
#pragma once

#include <cstdint>
#include <vector>

#include "host/model/model.hpp"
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

}  // namespace nrmf::tto
