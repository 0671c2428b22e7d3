// RMF-Integrator (DESIGN §1, §8): projected explicit Euler on the motion states,
//   a_t <- Pi_a(a_t | theta_t, w_t), theta_{t+1} <- Pi_R(theta_t Exp(w_t / fps)),
//   w_{t+1} <- Pi_w(w_t + a_t / fps | theta_{t+1}),
// batched over independent states, and a rollout. With projection off it is exactly the
// re-integration of DESIGN §2.
#pragma once

#include <functional>
#include <vector>

#include "kernels/mlp/field_set.hpp"
#include "kernels/projection/rmf_grad.hpp"

namespace nrmf {

struct IntegratorOptions {
  bool project = true;
  ProjectionOptions projection = [] {
    ProjectionOptions p;
    p.max_iterations = 3;  // a few iterations per step keep the rollout on the set
    return p;
  }();
  // After each step, a joint whose velocity points out of the pose set (the pose field above the
  // projection's tolerance there) loses that outward part along its unit pose-field gradient, as
  // a constraint stops a body at a wall. Without it the velocity keeps pushing each joint out and
  // the pose projection pulls it back every step: the rollout jitters (generate_experiment).
  bool stop_at_pose_boundary = false;
  // Called after each step of a rollout with the next state (21 rotations, 21 velocities), which
  // it may change: a constraint the fields do not model (generation keeps the torso upright).
  std::function<void(int step, Quatd* theta_next, Eigen::Vector3d* omega_next)> after_step;
};

// Per state of a batched step: the three projections it made.
struct StepResult {
  ProjectionResult pose, velocity, acceleration;
};

// theta_{t+1} <- Pi_R(theta_t Exp(w_t / fps)) for batch states of 21 joints each.
std::vector<ProjectionResult> pose_step(const FieldSet& fields, const Quatd* theta, const Eigen::Vector3d* omega, int batch,
                                        const ProjectionOptions& o, Quatd* theta_next);

// The outward-velocity removal of IntegratorOptions::stop_at_pose_boundary for batch states at
// theta, omega moved in place; states with pose f <= tolerance are left as they are.
void stop_at_pose_boundary(mlp::FieldEvaluator& pose, const Quatd* theta, Eigen::Vector3d* omega, int batch, double tolerance);

// One full step for batch states: acc (batch x 21) is projected in place, then the next pose and
// velocity are written to theta_next and omega_next.
std::vector<StepResult> integrator_step(const FieldSet& fields, const Quatd* theta, const Eigen::Vector3d* omega, Eigen::Vector3d* acc,
                                        int batch, const ProjectionOptions& o, Quatd* theta_next, Eigen::Vector3d* omega_next);

struct Rollout {
  int steps = 0;
  std::vector<Quatd> theta;                               // (steps + 1) x 21
  std::vector<Eigen::Vector3d> omega;                     // (steps + 1) x 21
  std::vector<Eigen::Vector3d> acc;                       // steps x 21, as used (after projection)
  std::vector<float> f_pose, f_velocity, f_acceleration;  // per step, after projection
};

// acc_proposal: steps x 21 accelerations to start each step from (data, or a task's guess);
// null: each step starts from the previous step's projected acceleration (zero at first).
Rollout integrate(const FieldSet& fields, const Quatd* theta0, const Eigen::Vector3d* omega0, const Eigen::Vector3d* acc_proposal,
                  int steps, const IntegratorOptions& o);

}  // namespace nrmf
