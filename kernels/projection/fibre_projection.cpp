// The position-preserving pose projection of fibre_projection.hpp.
#include "kernels/projection/fibre_projection.hpp"

#include <algorithm>
#include <cmath>

#include "kernels/projection/fibre.hpp"
#include "kernels/projection/rmf_grad.hpp"

namespace nrmf {

using Eigen::Vector3d;

namespace {

constexpr int JM = kModelledJoints;

// One offset per joint for the whole clip (FibreProjectionOptions::grid): candidates for joint m
// are turns by 2 pi i / grid about its bone (with the child turned back) or, for a leaf, about
// each body axis; all frames of all candidates go to the field in one batch per joint.
void search_offsets(mlp::FieldEvaluator& pose, const Fibre& fb, int J, Quatd* local, int T, int grid) {
  std::vector<float> x, f;
  for (int m = 0; m < JM; ++m) {
    const FibreKind kind = fb.kind[size_t(m)];
    if (kind == FibreKind::Fixed) continue;
    std::vector<std::vector<Vector3d>> cand;  // per candidate: the step of apply()
    for (int axis = 0; axis < (kind == FibreKind::Free ? 3 : 1); ++axis)
      for (int i = 1; i < grid; ++i) {
        std::vector<Vector3d> z(JM, Vector3d::Zero());
        z[size_t(m)][axis] = 2 * M_PI * i / grid;
        cand.push_back(z);
      }
    const int K = int(cand.size()) + 1;  // the current rotations are candidate 0
    // The offset is one for the clip: about 32 evenly spread frames choose it.
    const int stride = std::max(1, T / 32), S = (T + stride - 1) / stride;
    std::vector<Quatd> trial(size_t(K) * S * J);
    for (int k = 0; k < K; ++k)
      for (int i = 0; i < S; ++i) {
        Quatd* q = &trial[(size_t(k) * S + i) * J];
        std::copy_n(local + size_t(i) * stride * J, J, q);
        if (k > 0) move_in_fibre(fb, cand[size_t(k - 1)], 1.0, q);
      }
    std::vector<int> all(size_t(K) * S);
    for (size_t i = 0; i < all.size(); ++i) all[i] = int(i);
    pose_features_of_frames(trial.data(), J, all, x);
    f.resize(all.size());
    pose.forward(x.data(), int(all.size()), f.data());
    int best = 0;
    double best_sum = 0;
    for (int k = 0; k < K; ++k) {
      double sum = 0;
      for (int i = 0; i < S; ++i) sum += f[size_t(k) * S + i];
      if (k == 0 || sum < best_sum) best = k, best_sum = sum;
    }
    if (best > 0)
      for (int t = 0; t < T; ++t) move_in_fibre(fb, cand[size_t(best - 1)], 1.0, local + size_t(t) * J);
  }
}

}  // namespace

std::vector<ProjectionResult> project_poses_in_fibre(mlp::FieldEvaluator& pose, const Skeleton& s, Quatd* local, int T,
                                                     const FibreProjectionOptions& o) {
  const Fibre fb = fibre_of(s);
  const int J = s.size();
  std::vector<float> f0;
  if (o.grid > 1) {
    // f before the search, so the results report the whole projection.
    std::vector<int> all(static_cast<size_t>(T));
    for (int t = 0; t < T; ++t) all[size_t(t)] = t;
    std::vector<float> x0;
    pose_features_of_frames(local, J, all, x0);
    f0.resize(size_t(T));
    pose.forward(x0.data(), T, f0.data());
    search_offsets(pose, fb, J, local, T, o.grid);
  }
  std::vector<ProjectionResult> res(static_cast<size_t>(T));
  std::vector<int> active;
  for (int t = 0; t < T; ++t) active.push_back(t);
  std::vector<float> x, f, g, ft;
  for (int it = 0; !active.empty(); ++it) {
    const int n = int(active.size());
    pose_features_of_frames(local, J, active, x);
    f.resize(size_t(n)), g.resize(x.size());
    pose.forward_grad(x.data(), n, f.data(), g.data());
    // The Newton step of every active frame along its fibre, capped per joint.
    std::vector<std::vector<Vector3d>> steps(size_t(n), std::vector<Vector3d>(JM, Vector3d::Zero()));
    std::vector<int> go;
    for (int k = 0; k < n; ++k) {
      const int t = active[size_t(k)];
      ProjectionResult& r = res[size_t(t)];
      if (it == 0) r.f_initial = o.grid > 1 ? f0[size_t(t)] : f[size_t(k)];
      r.f_final = f[size_t(k)];
      r.iterations = it;
      r.converged = f[size_t(k)] <= o.tolerance;
      if (r.converged || it >= o.max_iterations) continue;
      const Quatd* q = local + size_t(t) * J;
      std::vector<Vector3d> b(JM);
      for (int m = 0; m < JM; ++m) b[size_t(m)] = body_gradient(q[m + 1], feature_gradient(q[m + 1], &g[(size_t(k) * JM + m) * 4]));
      std::vector<Vector3d>& d = steps[size_t(k)];
      double n2 = 0;
      for (int m = 0; m < JM; ++m) {
        if (fb.kind[size_t(m)] == FibreKind::Fixed) continue;
        // A turn xi of joint m turns each child c back, which its body frame sees as -R_c^T xi.
        Vector3d dm = b[size_t(m)];
        for (int c : fb.children[size_t(m)]) dm -= so3::act(q[c], b[size_t(c - 1)]);
        if (fb.kind[size_t(m)] == FibreKind::Free)
          d[size_t(m)] = dm;
        else
          d[size_t(m)].x() = dm.dot(fb.axis[size_t(m)]);
        n2 += d[size_t(m)].squaredNorm();
      }
      if (n2 < 1e-20) continue;
      double largest = 0;
      for (auto& v : d) v *= -o.eta * f[size_t(k)] / n2, largest = std::max(largest, v.norm());
      if (largest > o.max_angle)
        for (auto& v : d) v *= o.max_angle / largest;
      go.push_back(k);
    }
    // Backtracking: a frame keeps the first of step, step/2, ... that lowers f, else it stops.
    std::vector<int> next;
    std::vector<int> pending = go;
    std::vector<Quatd> saved;
    double scale = 1.0;
    for (int bt = 0; bt <= o.backtracks && !pending.empty(); ++bt, scale *= 0.5) {
      std::vector<int> frames;
      saved.assign(pending.size() * J, Quatd::identity());
      for (size_t i = 0; i < pending.size(); ++i) {
        const int t = active[size_t(pending[i])];
        std::copy_n(local + size_t(t) * J, J, &saved[i * J]);
        move_in_fibre(fb, steps[size_t(pending[i])], scale, local + size_t(t) * J);
        frames.push_back(t);
      }
      pose_features_of_frames(local, J, frames, x);
      ft.resize(frames.size());
      pose.forward(x.data(), int(frames.size()), ft.data());
      std::vector<int> again;
      for (size_t i = 0; i < pending.size(); ++i) {
        const int k = pending[i];
        if (ft[i] < f[size_t(k)]) {
          next.push_back(active[size_t(k)]);
        } else {
          std::copy_n(&saved[i * J], J, local + size_t(active[size_t(k)]) * J);
          again.push_back(k);
        }
      }
      pending.swap(again);
    }
    std::sort(next.begin(), next.end());
    active.swap(next);
  }
  return res;
}

}  // namespace nrmf
