// RMF-Grad (DESIGN §1, §8): projection onto the fields' zero-level sets. Poses move on
// SO(3)^21 by the exp map with the adaptive step alpha * f along each joint's unit Riemannian
// gradient; velocities and accelerations take Euclidean Newton steps x -= eta f grad / |grad|^2.
// Results are values: a projection that did not converge says so.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "kernels/mlp/evaluator.hpp"
#include "kernels/mlp/projection_options.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf {

// theta: batch x 21 local rotations, projected in place. The evaluator is the pose field's; it
// runs the loop where its backend does (FieldEvaluator::project_poses).
std::vector<ProjectionResult> project_poses(mlp::FieldEvaluator& pose, Quatd* theta, int batch, const ProjectionOptions& o);

// Velocity (v = omega, cond = theta) or acceleration (v = a, cond = theta, omega) projection; v is
// batch x 21, moved in place with the conditioning held fixed.
std::vector<ProjectionResult> project_motion(mlp::FieldEvaluator& field, FieldKind kind, const Quatd* theta, const Eigen::Vector3d* omega,
                                             Eigen::Vector3d* v, int batch, double fps, const ProjectionOptions& o);

// The CPU loops behind both (the default of FieldEvaluator): one batched forward_grad per
// iteration, converged samples leave the batch. shaders/pose_step.comp and motion_step.comp
// mirror their steps.
std::vector<ProjectionResult> project_poses_cpu(mlp::FieldEvaluator& pose, Quatd* theta, int batch, const ProjectionOptions& o);
std::vector<ProjectionResult> project_motion_cpu(mlp::FieldEvaluator& field, FieldKind kind, const Quatd* theta,
                                                 const Eigen::Vector3d* omega, Eigen::Vector3d* v, int batch, double fps,
                                                 const ProjectionOptions& o);

// The pose-field features (x: frames.size() x 21 x 4) of the listed frames of a clip of frames x J
// local rotations whose joint 0 is the (unmodelled) root; the clip-level projections share it.
void pose_features_of_frames(const Quatd* local, int J, const std::vector<int>& frames, std::vector<float>& x);

// The body-frame (right-trivialised) gradient of f at q from the quaternion gradient g:
// d/dxi f(q Exp(xi)) at 0 = 1/2 vec(conj(q) * g).
Eigen::Vector3d body_gradient(const Quatd& q, const Quatd& g);

// The gradient with respect to q from the gradient g (4 floats) with respect to q's pose-field
// feature, which is the w >= 0 representative: the sign follows q's.
inline Quatd feature_gradient(const Quatd& q, const float* g) {
  const double s = q.w < 0 ? -1.0 : 1.0;
  return {s * g[0], s * g[1], s * g[2], s * g[3]};
}

}  // namespace nrmf
