// Training of the trajectory field (kernels/priors/trajectory_field.hpp; docs/method.md
// "Trajectory fields"): windows of the training trials, perturbed by noise of a random scale, and
// the noise's own RMS as the distance target, as the NRMF authors' released code trains its
// temporal priors; no nearest-neighbour search.
#pragma once

#include <functional>

#include "host/dataset/dataset.hpp"
#include "host/training/trainer.hpp"
#include "kernels/priors/trajectory_field.hpp"

namespace nrmf {

// The joint each joint becomes in the mirror image (x -> -x): left and right swapped by name.
std::vector<int> mirror_joints(const Skeleton& s);

struct TrajectoryTrainOptions {
  int length = 21;  // frames per window: the window prior's
  int stride = 1;   // between the training windows
  // The noise's RMS per coordinate, log-uniform: from a capture's jitter to 15 cm, past the
  // 4 cm of the denoising protocol and what an in-betweening's first guess is off by.
  double sigma_min = 0.002, sigma_max = 0.15;
  // The share of noisy windows whose noise is smooth in time (four cosines per coordinate): white
  // noise alone teaches roughness, which smoothing already knows; smooth errors are the ones a
  // wrong trajectory makes.
  double smooth_share = 0.5;
  bool mirror = true;  // the left-right mirror of every window too
  TrainConfig train;
  // A field to continue from (its weights and normalisation; same length): score matching from
  // a fresh network drove every value to 0, where Softplus has no gradient left, so it fine-tunes
  // a field trained by distance regression first.
  const TrajectoryField* start = nullptr;
};

struct TrajectoryTrainReport {
  long windows = 0;  // clean windows, mirrors included
  TrainStats stats;
};

// Trains on the training part's trials (with the held-out ones too when `with_held_out`, for an
// oracle). With no training window of `length` frames the field is empty (and the report's windows 0).
TrajectoryField train_trajectory_field(const std::vector<Trial>& trials, bool with_held_out, const TrajectoryTrainOptions& o,
                                       TrajectoryTrainReport* report, const std::function<void(int, int, double, double)>& progress);

}  // namespace nrmf
