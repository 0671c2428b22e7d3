// Projected explicit Euler rollout (issue 5 item 2).
#include "host/motion/integrator.hpp"

namespace nrmf {

using Eigen::Vector3d;

Rollout integrate(const Model& model, const Quatd* theta0, const Vector3d* omega0, const Vector3d* acc_proposal, int steps,
                  const IntegratorOptions& o) {
  constexpr int J = kModelledJoints;
  const double fps = model.fps;
  auto pose = o.fields(model.field(FieldKind::Pose), FieldKind::Pose);
  auto vel = o.fields(model.field(FieldKind::Velocity), FieldKind::Velocity);
  auto accf = o.fields(model.field(FieldKind::Acceleration), FieldKind::Acceleration);
  Rollout r;
  r.steps = steps;
  r.theta.assign(theta0, theta0 + J);
  r.omega.assign(omega0, omega0 + J);
  std::vector<Vector3d> a(J, Vector3d::Zero());
  // Without projection the fields are still read (zero iterations), so rollouts can be compared.
  ProjectionOptions po = o.projection;
  if (!o.project) po.max_iterations = 0;
  for (int t = 0; t < steps; ++t) {
    Quatd* th = &r.theta[size_t(t) * J];
    Vector3d* w = &r.omega[size_t(t) * J];
    if (acc_proposal) std::copy_n(acc_proposal + size_t(t) * J, J, a.begin());
    const ProjectionResult pa = project_motion(*accf, 2, th, w, a.data(), 1, fps, po)[0];
    r.acc.insert(r.acc.end(), a.begin(), a.end());
    std::vector<Quatd> next(J);
    std::vector<Vector3d> wn(J);
    for (int j = 0; j < J; ++j) {
      next[j] = so3::canonical_hemisphere(so3::plus(th[j], Vector3d(w[j] / fps)));
      wn[j] = w[j] + a[j] / fps;
    }
    const ProjectionResult pr = project_poses(*pose, next.data(), 1, po)[0];
    const ProjectionResult pw = project_motion(*vel, 1, next.data(), nullptr, wn.data(), 1, fps, po)[0];
    r.theta.insert(r.theta.end(), next.begin(), next.end());
    r.omega.insert(r.omega.end(), wn.begin(), wn.end());
    r.f_pose.push_back(float(pr.f_final));
    r.f_velocity.push_back(float(pw.f_final));
    r.f_acceleration.push_back(float(pa.f_final));
  }
  return r;
}

}  // namespace nrmf
