// RMF-Grad projection loops over a batch. Each iteration is one batched field
// evaluation with input gradient; converged samples leave the batch. The device loop of
// kernels/vulkan/evaluator_vulkan.cpp mirrors it: shaders/projection_status.comp, pose_step.comp, motion_step.comp.
#include "kernels/projection/rmf_grad.hpp"

#include <algorithm>
#include <cmath>

#include "kernels/error.hpp"
#include "kernels/mlp/field_kind.hpp"
#include "kernels/parallel/thread_budget.hpp"

namespace nrmf {

using Eigen::Vector3d;
constexpr int J = kModelledJoints;

Vector3d body_gradient(const Quatd& q, const Quatd& g) { return 0.5 * (q.conjugate() * g).vec(); }

namespace {

// The loop both projections share: evaluate the active samples (one batched call), record f,
// apply the stopping test, and step the samples that go on. features(i, x) writes sample i's
// input row; step(i, f, g) moves sample i given f and df/dx; keep(i) saves sample i's state
// before its step and undo(i) restores it, so a sample whose last step raised f ends where f was
// lowest (projection never returns a less plausible state than the one it reached).
template <typename Features, typename Step, typename Keep, typename Undo>
std::vector<ProjectionResult> projection_loop(mlp::FieldEvaluator& field, int batch, int D, const ProjectionOptions& o, Features features,
                                              Step step, Keep keep, Undo undo) {
  std::vector<ProjectionResult> res(batch);
  std::vector<int> active;
  for (int i = 0; i < batch; ++i) active.push_back(i);
  std::vector<double> last(batch, 1e300);
  std::vector<float> x, f, g;
  for (int it = 0; !active.empty(); ++it) {
    parallel::adapt_threads();
    const int n = int(active.size());
    x.resize(size_t(n) * D), f.resize(n), g.resize(size_t(n) * D);
    for (int k = 0; k < n; ++k) features(active[k], &x[size_t(k) * D]);
    field.forward_grad(x.data(), n, f.data(), g.data());
    std::vector<int> next;
    for (int k = 0; k < n; ++k) {
      const int i = active[k];
      ProjectionResult& r = res[i];
      if (it == 0) r.f_initial = f[k];
      r.f_final = f[k];
      r.iterations = it;
      r.converged = f[k] <= o.tolerance;
      const bool stalled = last[i] - f[k] < o.min_decrease;
      if (r.converged || it >= o.max_iterations || (it > 0 && stalled)) {
        if (it > 0 && f[k] > last[i]) undo(i), r.f_final = last[i], r.iterations = it - 1;
        continue;
      }
      last[i] = f[k];
      next.push_back(i);
      keep(i);
      step(i, double(f[k]), &g[size_t(k) * D]);
    }
    active.swap(next);
  }
  return res;
}

}  // namespace

std::vector<ProjectionResult> project_poses_cpu(mlp::FieldEvaluator& field, Quatd* theta, int batch, const ProjectionOptions& o) {
  std::vector<Quatd> kept(size_t(batch) * J);
  return projection_loop(
      field, batch, J * 4, o, [&](int i, float* x) { field_features(FieldKind::Pose, theta + size_t(i) * J, nullptr, nullptr, 1.0, x); },
      [&](int i, double f, const float* g) {
        Quatd* q = theta + size_t(i) * J;
        const double step = o.alpha * f;
        for (int j = 0; j < J; ++j) {
          const float* gj = g + j * 4;
          const Quatd gq = feature_gradient(q[j], gj);
          if (o.rule == PoseStepRule::Group) {
            const Vector3d b = body_gradient(q[j], gq);
            const double nb = b.norm();
            if (nb > 1e-12) q[j] = so3::plus(q[j], Vector3d(-step * b / nb));
          } else {
            const double d = gq.dot(q[j]);
            const Quatd t{gq.w - d * q[j].w, gq.x - d * q[j].x, gq.y - d * q[j].y, gq.z - d * q[j].z};
            const double nt = t.norm();
            if (nt > 1e-12)
              q[j] = Quatd{q[j].w - step * t.w / nt, q[j].x - step * t.x / nt, q[j].y - step * t.y / nt, q[j].z - step * t.z / nt};
          }
          q[j] = so3::canonical_hemisphere(q[j].normalized());
        }
      },
      [&](int i) { std::copy_n(theta + size_t(i) * J, J, kept.begin() + long(i) * J); },
      [&](int i) { std::copy_n(kept.begin() + long(i) * J, J, theta + size_t(i) * J); });
}

std::vector<ProjectionResult> project_motion_cpu(mlp::FieldEvaluator& field, FieldKind k, const Quatd* theta, const Vector3d* omega,
                                                 Vector3d* v, int batch, double fps, const ProjectionOptions& o) {
  if (k == FieldKind::Pose) throw Error("project_motion: the pose field moves rotations (project_poses)");
  const bool velocity = k == FieldKind::Velocity;
  const int D = field_in_dim(k);
  // The field sees v / fps (velocity) or v / fps^2; its gradient in v's own units carries that factor.
  const double unit = velocity ? fps : fps * fps;
  std::vector<Vector3d> kept(size_t(batch) * J);
  return projection_loop(
      field, batch, J * D, o,
      [&](int i, float* x) {
        const size_t r = size_t(i) * J;
        // Velocity: v is the velocity; acceleration: v is the acceleration, omega the conditioning.
        field_features(k, theta + r, velocity ? v + r : omega + r, velocity ? nullptr : v + r, fps, x);
      },
      [&](int i, double f, const float* g) {
        double n2 = 0;
        std::vector<Vector3d> gv(J);
        for (int j = 0; j < J; ++j) {
          const float* gj = g + j * D + (velocity ? 4 : 7);
          gv[j] = Vector3d(gj[0], gj[1], gj[2]) / unit;
          n2 += gv[j].squaredNorm();
        }
        if (n2 < 1e-30) return;
        for (int j = 0; j < J; ++j) v[size_t(i) * J + j] -= o.eta * f * gv[j] / n2;
      },
      [&](int i) { std::copy_n(v + size_t(i) * J, J, kept.begin() + long(i) * J); },
      [&](int i) { std::copy_n(kept.begin() + long(i) * J, J, v + size_t(i) * J); });
}

void pose_features_of_frames(const Quatd* local, int joints, const std::vector<int>& frames, std::vector<float>& x) {
  x.resize(frames.size() * J * 4);
  for (size_t k = 0; k < frames.size(); ++k)
    field_features(FieldKind::Pose, local + size_t(frames[k]) * joints + 1, nullptr, nullptr, 1.0, &x[k * J * 4]);
}

std::vector<ProjectionResult> project_poses(mlp::FieldEvaluator& pose, Quatd* theta, int batch, const ProjectionOptions& o) {
  return pose.project_poses(theta, batch, o);
}

std::vector<ProjectionResult> project_motion(mlp::FieldEvaluator& field, FieldKind kind, const Quatd* theta, const Vector3d* omega,
                                             Vector3d* v, int batch, double fps, const ProjectionOptions& o) {
  return field.project_motion(kind, theta, omega, v, batch, fps, o);
}

}  // namespace nrmf

namespace nrmf::mlp {

std::vector<ProjectionResult> FieldEvaluator::project_poses(Quatd* theta, int batch, const ProjectionOptions& o) {
  return project_poses_cpu(*this, theta, batch, o);
}

std::vector<ProjectionResult> FieldEvaluator::project_motion(FieldKind kind, const Quatd* theta, const Eigen::Vector3d* omega,
                                                             Eigen::Vector3d* v, int batch, double fps, const ProjectionOptions& o) {
  return project_motion_cpu(*this, kind, theta, omega, v, batch, fps, o);
}

}  // namespace nrmf::mlp
