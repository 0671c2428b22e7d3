// The position-metric pose projection of metric_projection.hpp: per frame, the step d minimising
// |A d - c|^2 + rotation_cost |d|^2 subject to b^T d = -eta f, with A the FK Jacobian of all joints'
// positions (its normal matrix formed by the tree's structure, position_normal_matrix), b the
// field's body gradient (zero on the root) and c the temporal term (or zero).
#include "kernels/projection/metric_projection.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "kernels/projection/rmf_grad.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf {

using Eigen::Vector3d;

namespace {

constexpr int JM = kModelledJoints;

// The step of one frame: rotation perturbations of all J joints (3 J) then the root translation,
// the linear model's decrease of f along it, and whether it turned some joint beyond max_angle
// and was cut back.
struct MetricStep {
  Eigen::VectorXd d;
  double predicted = 0;
  bool clamped = false;
};

// c (3 J, may be null): the joint moves the step should make besides reaching the set.
MetricStep metric_step(const Skeleton& s, const Quatd* q, const Vector3d& root, const float* g, double f, double cost, const Vector3d* c,
                       const MetricProjectionOptions& o) {
  const int J = s.size();
  const FkJacobianLayout L{J};
  const int n = 3 * J + 3;
  std::vector<Vector3d> P(J);
  std::vector<Quatd> G(J);
  forward_kinematics(s, 1, &root, q, P.data(), G.data());
  Eigen::MatrixXd M = position_normal_matrix(s, P.data(), G.data());
  M.diagonal().head(3 * J).array() += cost;
  M.diagonal().tail(3).array() += 1e-9;  // the root translation: positions alone cost it
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  for (int m = 0; m < JM; ++m) b.segment<3>(L.rotation(m + 1)) = body_gradient(q[m + 1], feature_gradient(q[m + 1], g + m * 4));
  const Eigen::LLT<Eigen::MatrixXd> llt(M);
  const Eigen::VectorXd y = llt.solve(b);
  const double by = b.dot(y);
  MetricStep st;
  st.d = Eigen::VectorXd::Zero(n);
  if (!(by > 1e-20)) return st;
  // min |A d - c|^2 / 2 + cost |d_rot|^2 / 2 subject to f + b^T d = (1 - eta) f.
  if (c) st.d = llt.solve(position_gradient_vector(s, P.data(), G.data(), c));
  st.d += (-o.eta * f - b.dot(st.d)) / by * y;
  double largest = 0;
  for (int k = 0; k < J; ++k) largest = std::max(largest, st.d.segment<3>(L.rotation(k)).norm());
  st.clamped = largest > o.max_angle;
  if (st.clamped) st.d *= o.max_angle / largest;
  st.predicted = -b.dot(st.d);
  return st;
}

// x: T x J vectors smoothed over frames by a Gaussian of sigma frames, cut at 3 sigma and
// renormalised at the clip's ends.
std::vector<Vector3d> temporal_smooth(const std::vector<Vector3d>& x, int T, int J, double sigma) {
  const int R = std::max(1, int(std::ceil(3 * sigma)));
  std::vector<double> w(size_t(R) + 1);
  for (int k = 0; k <= R; ++k) w[size_t(k)] = std::exp(-0.5 * k * k / (sigma * sigma));
  std::vector<Vector3d> out(x.size(), Vector3d::Zero());
  for (int t = 0; t < T; ++t) {
    double sum = 0;
    for (int u = std::max(0, t - R); u <= std::min(T - 1, t + R); ++u) {
      const double wk = w[size_t(std::abs(u - t))];
      sum += wk;
      for (int j = 0; j < J; ++j) out[size_t(t) * J + j] += wk * x[size_t(u) * J + j];
    }
    for (int j = 0; j < J; ++j) out[size_t(t) * J + j] /= sum;
  }
  return out;
}

void apply(const Skeleton& s, const Eigen::VectorXd& d, double scale, Quatd* q, Vector3d& root) {
  const int J = s.size();
  const FkJacobianLayout L{J};
  for (int k = 0; k < J; ++k) q[k] = so3::canonical_hemisphere(so3::plus(q[k], Vector3d(scale * d.segment<3>(L.rotation(k)))));
  root += scale * d.segment<3>(L.translation());
}

}  // namespace

std::vector<ProjectionResult> project_poses_in_position_metric(mlp::FieldEvaluator& pose, const Skeleton& s, Quatd* local, Vector3d* root,
                                                               int T, const MetricProjectionOptions& o) {
  const int J = s.size();
  std::vector<ProjectionResult> res(static_cast<size_t>(T));
  // With temporal_sigma: each frame's joints also move towards the clip's smoothed joint moves so
  // far, c = smooth(P - P0) - (P - P0), so that independent frames add no jitter.
  const bool temporal = o.temporal_sigma > 0 && T > 2;
  std::vector<Vector3d> P0, P, c;
  if (temporal) {
    P0.resize(size_t(T) * J), P.resize(P0.size());
    forward_kinematics(s, T, root, local, P0.data());
  }
  // Per frame, the rotation cost in use: where a cheap turn the linear model overrates (a twist
  // that barely lowers f, taken far) needs cutting to max_angle, lowers f by less than a quarter
  // of the prediction, or fails every halving, the frame goes on with turns 10x dearer, as
  // Levenberg-Marquardt raises its damping.
  std::vector<double> cost(static_cast<size_t>(T), o.rotation_cost);
  std::vector<int> active;
  for (int t = 0; t < T; ++t) active.push_back(t);
  std::vector<float> x, f, g, ft;
  for (int it = 0; !active.empty(); ++it) {
    const int n = int(active.size());
    if (temporal) {
      forward_kinematics(s, T, root, local, P.data());
      for (size_t i = 0; i < P.size(); ++i) P[i] -= P0[i];
      c = temporal_smooth(P, T, J, o.temporal_sigma);
      for (size_t i = 0; i < P.size(); ++i) c[i] -= P[i];
    }
    pose_features_of_frames(local, J, active, x);
    f.resize(size_t(n)), g.resize(x.size());
    pose.forward_grad(x.data(), n, f.data(), g.data());
    std::vector<MetricStep> steps(static_cast<size_t>(n));
#pragma omp parallel for schedule(dynamic, 8)
    for (int k = 0; k < n; ++k) {
      const int t = active[size_t(k)];
      ProjectionResult& r = res[size_t(t)];
      if (it == 0) r.f_initial = f[size_t(k)];
      r.f_final = f[size_t(k)];
      r.iterations = it;
      r.converged = f[size_t(k)] <= o.tolerance;
      if (r.converged || it >= o.max_iterations) continue;
      steps[size_t(k)] = metric_step(s, local + size_t(t) * J, root[t], &g[size_t(k) * JM * 4], f[size_t(k)], cost[size_t(t)],
                                     temporal ? &c[size_t(t) * J] : nullptr, o);
      if (steps[size_t(k)].clamped && cost[size_t(t)] < o.max_cost_growth * o.rotation_cost) cost[size_t(t)] *= 10;
    }
    std::vector<int> pending;
    for (int k = 0; k < n; ++k)
      if (steps[size_t(k)].d.size() > 0 && steps[size_t(k)].d.squaredNorm() > 0) pending.push_back(k);
    // Backtracking: a frame keeps the first of step, step/2, ... that lowers f, else it stops.
    std::vector<int> next;
    double scale = 1.0;
    for (int bt = 0; bt <= o.backtracks && !pending.empty(); ++bt, scale *= 0.5) {
      std::vector<Quatd> saved(pending.size() * J);
      std::vector<Vector3d> saved_root(pending.size());
      std::vector<int> frames;
      for (size_t i = 0; i < pending.size(); ++i) {
        const int t = active[size_t(pending[i])];
        std::copy_n(local + size_t(t) * J, J, &saved[i * J]);
        saved_root[i] = root[t];
        apply(s, steps[size_t(pending[i])].d, scale, local + size_t(t) * J, root[t]);
        frames.push_back(t);
      }
      pose_features_of_frames(local, J, frames, x);
      ft.resize(frames.size());
      pose.forward(x.data(), int(frames.size()), ft.data());
      std::vector<int> again;
      for (size_t i = 0; i < pending.size(); ++i) {
        const int k = pending[i], t = active[size_t(k)];
        if (ft[i] < f[size_t(k)]) {
          next.push_back(t);
          // Less than a quarter of the predicted decrease: the linear model overrates cheap turns.
          if (f[size_t(k)] - ft[i] < 0.25 * scale * steps[size_t(k)].predicted && cost[size_t(t)] < o.max_cost_growth * o.rotation_cost)
            cost[size_t(t)] *= 10;
        } else {
          std::copy_n(&saved[i * J], J, local + size_t(t) * J);
          root[t] = saved_root[i];
          again.push_back(k);
        }
      }
      pending.swap(again);
    }
    for (int k : pending) {
      const int t = active[size_t(k)];
      if (cost[size_t(t)] < o.max_cost_growth * o.rotation_cost) cost[size_t(t)] *= 10, next.push_back(t);
    }
    std::sort(next.begin(), next.end());
    active.swap(next);
  }
  return res;
}

}  // namespace nrmf
