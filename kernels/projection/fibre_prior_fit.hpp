// The rotations positions cannot see, set by the model's rotation prior: the
// fibre coordinates of a whole clip (fibre.hpp) move to the minimum of the prior's whitened
// residuals plus a smoothness term on each joint's local rotation between frames, no joint moving.
#pragma once

#include <Eigen/Core>

#include "kernels/priors/rotation_prior.hpp"
#include "kernels/skeleton/skeleton.hpp"

namespace nrmf {

struct FibrePriorFitOptions {
  int iterations = 10;  // Levenberg-Marquardt steps over the clip
  // rad per frame: the spread of a local rotation's change from one frame to the next. Where
  // positions leave a twist ambiguous (a straight arm), the frames beside it set it. 0: every
  // frame is fitted alone.
  double smoothing = 0;
  // A step that lowers the cost by less than this fraction of it ends the fit. Ceres' default
  // function tolerance is 1e-6; the default polishes on, and a task that optimises the rotations
  // further afterwards stops at 1e-6.
  double function_tolerance = 1e-8;
};

// Ceres-style summary: the cost sum |r|^2 before and after, the steps that lowered it, and whether
// the fit converged: a step lowered the cost by less than 1e-6 of it (Ceres' default function
// tolerance, where Ceres stops; this fit polishes on to function_tolerance), or no step could
// lower it at all.
struct FibrePriorFitResult {
  double initial_cost = 0, final_cost = 0;
  int accepted_steps = 0;
  bool converged = false;
};

// local: frames x s.size() local rotations (joint 0: the root, not modelled), moved in place.
FibrePriorFitResult fit_fibre_to_prior(const Skeleton& s, Quatd* local, int frames, const RotationPrior& prior,
                                       const FibrePriorFitOptions& o);

// The least-squares model that the fit solves, dense (for tests and small clips): the residual r
// (per frame the prior's 3 per modelled joint, then per pair of frames the smoothness term's) and
// J_r_z, its Jacobian in the frames' fibre coordinates (Fibre::slots, frame after frame).
struct FibrePriorModel {
  Eigen::VectorXd r;
  Eigen::MatrixXd J_r_z;
};
FibrePriorModel fibre_prior_model(const Skeleton& s, const Quatd* local, int frames, const RotationPrior& prior, double smoothing);

}  // namespace nrmf
