// RMF-Grad (DESIGN §1, §8; issue 5): projection onto the fields' zero-level sets. Poses move on
// SO(3)^21 by the exp map with the adaptive step alpha * f along each joint's unit Riemannian
// gradient; velocities and accelerations take Euclidean Newton steps x -= eta f grad / |grad|^2.
// Results are values: a projection that did not converge says so.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "kernels/mlp/evaluator.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf {

enum class PoseStepRule {
  Group,  // q_j <- q_j Exp(-alpha f g_j / |g_j|), g_j the body-frame gradient (right-trivialised)
  Nrdf,   // NRDF: q_j <- normalize(q_j - alpha f t_j / |t_j|), t_j the gradient projected on T_q S^3
};

struct ProjectionOptions {
  PoseStepRule rule = PoseStepRule::Group;
  double alpha = 1.0;        // pose step: alpha * f per joint (rad of half-angle distance units)
  double eta = 0.5;          // velocity / acceleration Newton damping
  int max_iterations = 30;
  double tolerance = 2e-3;   // converged once f <= tolerance
  double min_decrease = 1e-6;  // stop when f stops decreasing by more than this
};

struct ProjectionResult {
  int iterations = 0;
  double f_initial = 0, f_final = 0;
  bool converged = false;
};

// theta: batch x 21 local rotations, projected in place. The evaluator is the pose field's.
std::vector<ProjectionResult> project_poses(mlp::FieldEvaluator& pose, Quatd* theta, int batch, const ProjectionOptions& o);

// Velocity (kind 1: v = omega, cond = theta) or acceleration (kind 2: v = a, cond = theta, omega)
// projection; v is batch x 21, moved in place with the conditioning held fixed.
std::vector<ProjectionResult> project_motion(mlp::FieldEvaluator& field, int kind, const Quatd* theta,
                                             const Eigen::Vector3d* omega, Eigen::Vector3d* v, int batch, double fps,
                                             const ProjectionOptions& o);

// The body-frame (right-trivialised) gradient of f at q from the quaternion gradient g:
// d/dxi f(q Exp(xi)) at 0 = 1/2 vec(conj(q) * g).
Eigen::Vector3d body_gradient(const Quatd& q, const Quatd& g);

}  // namespace nrmf
