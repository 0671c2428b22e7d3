// RMF-Grad in the joint positions' metric: each step is the pose change that
// lowers the pose field's linear model to zero while moving the joints least, so a projection of
// a fitted motion keeps its fit. Damped Newton steps with backtracking; results are values.
#pragma once

#include <vector>

#include "kernels/mlp/evaluator.hpp"
#include "kernels/skeleton/skeleton.hpp"

namespace nrmf {

// The defaults are denoise's and fit2d's (host/tto/denoise.hpp says how they were chosen).
struct MetricProjectionOptions {
  int max_iterations = 10;  // 0: no projection
  double eta = 1.0;         // Newton damping: the linear model's step to f = 0, times eta
  double tolerance = 2e-3;  // converged once f <= tolerance
  // m^2 per rad^2: what turning a joint costs beside the joints it moves. Small: steps go to
  // rotations positions cannot see (twists, leaves), where the field alone decides; large: the
  // field's own direction, whatever it moves.
  double rotation_cost = 3e-3;
  // A frame whose step needs cutting to max_angle, lowers f by under a quarter of the linear
  // model's prediction or fails every halving goes on with rotation_cost 10x higher, up to this
  // factor (1: never), as Levenberg-Marquardt raises its damping.
  double max_cost_growth = 1;
  double max_angle = 0.2;  // rad, per joint and iteration
  // Frames: each step also moves the frame's joints towards the Gaussian-smoothed (over the clip)
  // joint moves of the projection so far, so that frames projected alone add no jitter. 0: off.
  double temporal_sigma = 1;
  int backtracks = 3;  // halvings of a step that does not lower f
};

// local: frames x s.size() local rotations, root: frames root positions, both moved in place.
// The root's rotation and position move too (f does not see them; they hold the joints).
std::vector<ProjectionResult> project_poses_in_position_metric(mlp::FieldEvaluator& pose, const Skeleton& s, Quatd* local,
                                                               Eigen::Vector3d* root, int frames, const MetricProjectionOptions& o);

}  // namespace nrmf
