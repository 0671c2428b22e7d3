// The projected explicit Euler step and rollout of rmf_integrator.hpp.
#include "kernels/projection/rmf_integrator.hpp"

#include "kernels/mlp/field_kind.hpp"

namespace nrmf {

using Eigen::Vector3d;
constexpr int J = kModelledJoints;

std::vector<ProjectionResult> pose_step(const FieldSet& fields, const Quatd* theta, const Vector3d* omega, int batch,
                                        const ProjectionOptions& o, Quatd* theta_next) {
  for (size_t k = 0; k < size_t(batch) * J; ++k)
    theta_next[k] = so3::canonical_hemisphere(so3::plus(theta[k], Vector3d(omega[k] / fields.fps)));
  return project_poses(fields[FieldKind::Pose], theta_next, batch, o);
}

void stop_at_pose_boundary(mlp::FieldEvaluator& pose, const Quatd* theta, Vector3d* omega, int batch, double tolerance) {
  std::vector<float> x(size_t(batch) * J * 4), g(x.size()), f(static_cast<size_t>(batch));
  for (int i = 0; i < batch; ++i)
    field_features(FieldKind::Pose, theta + size_t(i) * J, nullptr, nullptr, 1.0, x.data() + size_t(i) * J * 4);
  pose.forward_grad(x.data(), batch, f.data(), g.data());
  for (int i = 0; i < batch; ++i) {
    if (f[size_t(i)] <= tolerance) continue;
    for (int j = 0; j < J; ++j) {
      const size_t k = size_t(i) * J + j;
      const Vector3d b = body_gradient(theta[k], feature_gradient(theta[k], g.data() + k * 4));
      const double nb = b.norm();
      if (nb < 1e-12) continue;
      const double out = omega[k].dot(b) / nb;
      if (out > 0) omega[k] -= out * b / nb;
    }
  }
}

std::vector<StepResult> integrator_step(const FieldSet& fields, const Quatd* theta, const Vector3d* omega, Vector3d* acc, int batch,
                                        const ProjectionOptions& o, Quatd* theta_next, Vector3d* omega_next) {
  const double fps = fields.fps;
  const auto pa = project_motion(fields[FieldKind::Acceleration], FieldKind::Acceleration, theta, omega, acc, batch, fps, o);
  for (size_t k = 0; k < size_t(batch) * J; ++k) omega_next[k] = omega[k] + acc[k] / fps;
  const auto pr = pose_step(fields, theta, omega, batch, o, theta_next);
  const auto pw = project_motion(fields[FieldKind::Velocity], FieldKind::Velocity, theta_next, nullptr, omega_next, batch, fps, o);
  std::vector<StepResult> r(static_cast<size_t>(batch));
  for (int i = 0; i < batch; ++i) r[size_t(i)] = {pr[size_t(i)], pw[size_t(i)], pa[size_t(i)]};
  return r;
}

Rollout integrate(const FieldSet& fields, const Quatd* theta0, const Vector3d* omega0, const Vector3d* acc_proposal, int steps,
                  const IntegratorOptions& o) {
  Rollout r;
  r.steps = steps;
  r.theta.assign(theta0, theta0 + J);
  r.omega.assign(omega0, omega0 + J);
  r.theta.resize(size_t(steps + 1) * J);
  r.omega.resize(size_t(steps + 1) * J);
  std::vector<Vector3d> a(J, Vector3d::Zero());
  // Without projection the fields are still read (zero iterations), so rollouts can be compared.
  ProjectionOptions po = o.projection;
  if (!o.project) po.max_iterations = 0;
  for (int t = 0; t < steps; ++t) {
    if (acc_proposal) std::copy_n(acc_proposal + size_t(t) * J, J, a.begin());
    const StepResult s = integrator_step(fields, &r.theta[size_t(t) * J], &r.omega[size_t(t) * J], a.data(), 1, po,
                                         &r.theta[size_t(t + 1) * J], &r.omega[size_t(t + 1) * J])[0];
    if (o.after_step) o.after_step(t, &r.theta[size_t(t + 1) * J], &r.omega[size_t(t + 1) * J]);
    if (o.project && o.stop_at_pose_boundary)
      stop_at_pose_boundary(fields[FieldKind::Pose], &r.theta[size_t(t + 1) * J], &r.omega[size_t(t + 1) * J], 1, po.tolerance);
    r.acc.insert(r.acc.end(), a.begin(), a.end());
    r.f_pose.push_back(float(s.pose.f_final));
    r.f_velocity.push_back(float(s.velocity.f_final));
    r.f_acceleration.push_back(float(s.acceleration.f_final));
  }
  return r;
}

}  // namespace nrmf
