// RMF-Grad within the poses that give the same joint positions: a joint with one
// child can twist about the bone to that child, the child counter-twisting, and a leaf joint (head,
// wrists, feet) can turn freely, without moving any joint. Positions cannot see these rotations,
// so only the pose field can set them; this projection moves them alone, onto the field's zero
// set, by damped Newton steps on f along the fibre with backtracking. Results are values.
#pragma once

#include <vector>

#include "kernels/mlp/evaluator.hpp"
#include "kernels/skeleton/skeleton.hpp"

namespace nrmf {

struct FibreProjectionOptions {
  int max_iterations = 20;
  double eta = 0.5;         // Newton damping: the linear model's step to f = 0, times eta
  double max_angle = 0.5;   // rad, per joint and iteration
  double tolerance = 2e-3;  // converged once f <= tolerance
  int backtracks = 3;       // halvings of a step that does not lower f
  // Before the Newton steps, a search over one offset per joint for the whole clip: each joint's
  // twist (a leaf: its turn about each body axis) at `grid` angles around the circle, the one with
  // the lowest summed f kept, joints in kinematic order. A twist that positions cannot see is
  // often far off (a whole quarter turn), beyond where the field's gradient leads back. 0: off.
  int grid = 0;
};

// local: frames x s.size() local rotations (joint 0: the root, not modelled), moved in place;
// pose: the pose field's evaluator; the skeleton's joints 1..21 are the modelled ones.
std::vector<ProjectionResult> project_poses_in_fibre(mlp::FieldEvaluator& pose, const Skeleton& s, Quatd* local, int frames,
                                                     const FibreProjectionOptions& o);

}  // namespace nrmf
