// The tasks' shared initialisation (DESIGN §8 recipe): bone lengths as medians of measured bones,
// per-frame Levenberg-Marquardt IK to (smoothed) joints, and foot contacts from the result.
#include "host/tto/initialise.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "host/import/retarget.hpp"
#include "host/tto/scene.hpp"
#include "host/tto/smoothing.hpp"
#include "kernels/parallel/thread_budget.hpp"

namespace nrmf::tto {

using Eigen::Vector3d;

std::vector<double> median_bone_lengths(const Skeleton& s, const std::vector<Vector3d>& y, int frames,
                                        const std::vector<double>& visibility, double noise) {
  std::vector<double> out = s.bone_lengths();
  for (int j = 1; j < s.size(); ++j) {
    std::vector<double> d;
    for (int t = 0; t < frames; ++t) {
      const size_t a = size_t(t) * s.size() + j, b = size_t(t) * s.size() + s.parents[j];
      if (visibility.empty() || (visibility[a] > 0 && visibility[b] > 0)) d.push_back((y[a] - y[b]).squaredNorm());
    }
    if (d.empty()) continue;
    std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
    out[j] = std::sqrt(std::max(0.0, d[d.size() / 2] - noise));
  }
  out[0] = 0;
  return out;
}

double bone_noise_variance(const Skeleton& sk, const std::vector<Vector3d>& y, int T, const std::vector<double>& visibility) {
  const int J = sk.size();
  std::vector<double> s;
  auto seen = [&](int t, int j) { return visibility.empty() || visibility[size_t(t) * J + j] > 0; };
  auto bone = [&](int t, int j) { return Vector3d(y[size_t(t) * J + j] - y[size_t(t) * J + sk.parents[j]]); };
  for (int t = 1; t + 1 < T; ++t)
    for (int j = 1; j < J; ++j) {
      bool all = true;
      for (int u = t - 1; u <= t + 1; ++u) all = all && seen(u, j) && seen(u, sk.parents[j]);
      if (!all) continue;
      const Vector3d a = bone(t + 1, j) - 2 * bone(t, j) + bone(t - 1, j);
      for (int c = 0; c < 3; ++c) s.push_back(a[c] * a[c]);
    }
  if (s.empty()) return 0;
  std::nth_element(s.begin(), s.begin() + long(s.size() / 2), s.end());
  // White noise n: Var(n_{t+1} - 2 n_t + n_{t-1}) = 6 Var(n); the median of a chi-square with one
  // degree of freedom is 0.4549 times its mean.
  return s[s.size() / 2] / (6 * 0.4549);
}

double joint_noise_variance(const Skeleton& s, const std::vector<Vector3d>& y, int T, const std::vector<double>& visibility) {
  return 0.5 * bone_noise_variance(s, y, T, visibility);
}

double smoothing_noise_gain(double sigma) {
  if (sigma <= 0) return 1;
  const int r = int(std::ceil(3 * sigma));
  double sum = 0, sum2 = 0;
  for (int k = -r; k <= r; ++k) {
    const double w = std::exp(-0.5 * k * k / (sigma * sigma));
    sum += w, sum2 += w * w;
  }
  return sum2 / (sum * sum);
}

double smoothed_bone_noise(const Skeleton& s, const std::vector<Vector3d>& y, int T, const std::vector<double>& visibility, double sigma) {
  return 3 * bone_noise_variance(s, y, T, visibility) * smoothing_noise_gain(sigma);
}

Skeleton fit_rest_directions(const Skeleton& base, const std::vector<Vector3d>& y, int T, const std::vector<double>& visibility) {
  Skeleton out = base;
  const int J = base.size();
  const auto children = base.children();
  auto seen = [&](int t, int j) { return visibility.empty() || visibility[size_t(t) * J + j] > 0; };
  for (int p = 0; p < J; ++p) {
    const std::vector<int>& c = children[size_t(p)];
    if (c.size() < 2) continue;
    const size_t k = c.size();
    std::vector<Vector3d> canonical(k), u(k), b(k);
    std::vector<double> len(k, 0.0), w(k, 1.0);
    std::vector<int> frames;
    for (int t = 0; t < T; ++t) {
      bool all = seen(t, p);
      for (int ci : c) all = all && seen(t, ci);
      if (all) frames.push_back(t);
    }
    if (frames.size() < 3) continue;
    for (size_t i = 0; i < k; ++i) {
      canonical[i] = base.offsets[size_t(c[i])].norm() > 0 ? Vector3d(base.offsets[size_t(c[i])].normalized()) : Vector3d::Zero();
      for (int t : frames) len[i] += (y[size_t(t) * J + c[i]] - y[size_t(t) * J + p]).norm() / double(frames.size());
      u[i] = canonical[i] * len[i];
    }
    for (int round = 0; round < 4; ++round) {
      std::vector<Vector3d> sum(k, Vector3d::Zero());
      for (int t : frames) {
        for (size_t i = 0; i < k; ++i) b[i] = y[size_t(t) * J + c[i]] - y[size_t(t) * J + p];
        const Eigen::Matrix3d R = kabsch(u, b, w);
        for (size_t i = 0; i < k; ++i) sum[i] += R.transpose() * b[i] / double(frames.size());
      }
      u = sum;
    }
    // The gauge: the fitted configuration turned as a whole onto the canonical directions.
    for (size_t i = 0; i < k; ++i) b[i] = canonical[i] * u[i].norm();
    const Eigen::Matrix3d Q = kabsch(u, b, w);
    for (size_t i = 0; i < k; ++i)
      if (u[i].norm() >= 0.01 && canonical[i].norm() > 0)
        out.offsets[size_t(c[i])] = (Q * u[i]).normalized() * base.offsets[size_t(c[i])].norm();
  }
  return out;
}

namespace {

// Levenberg-Marquardt on one frame's root translation and 22 rotations, bones fixed; joint i's
// residual is weighted by w[i] (null: all 1).
void ik_frame(const Skeleton& s, const Vector3d* y, const double* w, Vector3d& root, Quatd* rot, int iterations) {
  const int J = s.size();
  const FkJacobianLayout L{J};
  double lambda = 1e-3;
  auto residual = [&](const Vector3d& r, const Quatd* q, Eigen::VectorXd& e) {
    std::vector<Vector3d> P(J);
    forward_kinematics(s, 1, &r, q, P.data());
    e.resize(3 * J);
    for (int i = 0; i < J; ++i) e.segment<3>(3 * i) = (w ? std::sqrt(w[i]) : 1.0) * (P[i] - y[i]);
    return 0.5 * e.squaredNorm();
  };
  Eigen::VectorXd e;
  double cost = residual(root, rot, e);
  for (int it = 0; it < iterations; ++it) {
    // A^T W A by the tree's structure and A^T W (p - y) by subtree sums: neither forms A.
    std::vector<Vector3d> P(J), r(J);
    std::vector<Quatd> G(J);
    forward_kinematics(s, 1, &root, rot, P.data(), G.data());
    Eigen::MatrixXd H = position_normal_matrix(s, P.data(), G.data(), w);
    for (int i = 0; i < J; ++i) r[i] = (w ? w[i] : 1.0) * (P[i] - y[i]);
    const Eigen::VectorXd b = position_gradient_vector(s, P.data(), G.data(), r.data());
    H.diagonal().array() += lambda * (1.0 + H.diagonal().array());
    const Eigen::VectorXd dx = -H.ldlt().solve(b);
    std::vector<Quatd> q2(rot, rot + J);
    for (int k = 0; k < J; ++k) q2[k] = so3::canonical_hemisphere(so3::plus(rot[k], Vector3d(dx.segment<3>(L.rotation(k)))));
    const Vector3d r2 = root + dx.segment<3>(L.translation());
    Eigen::VectorXd e2;
    const double c2 = residual(r2, q2.data(), e2);
    if (c2 < cost) {
      const bool settled = cost - c2 < 1e-9 * cost;
      std::copy(q2.begin(), q2.end(), rot);
      root = r2, e = e2, cost = c2;
      lambda = std::max(1e-6, lambda * 0.3);
      if (settled) break;
    } else {
      lambda *= 10;
      if (lambda > 1e6) break;
    }
  }
}

}  // namespace

Variables initialise_from_joints(const Skeleton& base, const std::vector<Vector3d>& y, int T, const InitialiseOptions& o) {
  const double sigma = o.sigma;
  const int ik_iterations = o.ik_iterations;
  const std::vector<double>& visibility = o.visibility;
  const std::vector<double>& bones = o.bones;
  const bool fit_rest = o.fit_rest, debias_bones = o.debias_bones;
  const int J = base.size();
  Variables v;
  v.frames = T;
  // Bones from the smoothed joints: a length measured between two noisy points is biased upward
  // (by about 3 cm for a 10 cm bone at 4 cm noise); smoothing shrinks that bias and debias_bones
  // takes off what is left.
  const std::vector<Vector3d> target = masked_gaussian_smooth(y, visibility, T, J, sigma);
  v.base = fit_rest && bones.empty() ? fit_rest_directions(base, target, T, visibility) : base;
  if (bones.empty())
    v.bone = median_bone_lengths(v.base, target, T, visibility, debias_bones ? smoothed_bone_noise(base, y, T, visibility, sigma) : 0.0);
  else
    v.bone = bones;
  const Skeleton s = v.skeleton();
  v.root.resize(T);
  v.rot.assign(size_t(T) * J, Quatd::identity());
  const double* w = visibility.empty() ? nullptr : visibility.data();
  // The root starts at the pelvis when it is seen, else where the previous frame left it.
  auto root_guess = [&](int t, int from) {
    if (!w || w[size_t(t) * J] > 0) return target[size_t(t) * J];
    if (from >= 0) return v.root[from];
    Vector3d mean = Vector3d::Zero();
    double n = 0;
    for (int i = 0; i < J; ++i)
      if (w[size_t(t) * J + i] > 0) mean += target[size_t(t) * J + i], n += 1;
    return Vector3d(n > 0 ? Vector3d(mean / n) : Vector3d::Zero());
  };
  constexpr int kSegment = 32;
  auto solve = [&](int t, int from, int iterations) {
    if (from >= 0) std::copy_n(&v.rot[size_t(from) * J], J, &v.rot[size_t(t) * J]);
    v.root[t] = root_guess(t, from);
    ik_frame(s, &target[size_t(t) * J], w ? w + size_t(t) * J : nullptr, v.root[t], &v.rot[size_t(t) * J], iterations);
  };
  const int warm = std::min(T, int(o.warm_root.size()));
  for (int t = 0; t < warm; ++t) {
    v.root[t] = o.warm_root[t];
    std::copy_n(&o.warm_rot[size_t(t) * J], J, &v.rot[size_t(t) * J]);
  }
  for (int t0 = warm; t0 < T; t0 += kSegment) solve(t0, t0 == warm ? warm - 1 : t0 - kSegment, 4 * ik_iterations);
  const int segments = (T - warm + kSegment - 1) / kSegment;
  parallel::adapt_threads();
#pragma omp parallel for schedule(dynamic)
  for (int k = 0; k < segments; ++k)
    for (int t = warm + k * kSegment + 1; t < std::min(T, warm + (k + 1) * kSegment); ++t) solve(t, t - 1, ik_iterations);
  return v;
}

std::vector<double> foot_contacts(const std::vector<Vector3d>& P, int T, double fps, double& floor) {
  const int J = kCanonicalJoints;
  std::vector<double> h;
  for (int t = 0; t < T; ++t)
    for (int j : kFootJoints) h.push_back(P[size_t(t) * J + j].y());
  std::nth_element(h.begin(), h.begin() + long(h.size() / 50), h.end());
  floor = h[h.size() / 50];
  std::vector<double> c(size_t(T) * 4, 0.0);
  for (int t = 0; t < T; ++t)
    for (int f = 0; f < 4; ++f) {
      const int j = kFootJoints[f];
      const Vector3d& p = P[size_t(t) * J + j];
      const Vector3d& q = P[size_t(std::min(t + 1, T - 1)) * J + j];
      const Vector3d& o = P[size_t(std::max(t - 1, 0)) * J + j];
      Vector3d d = q - o;
      d.y() = 0;
      const double speed = d.norm() * fps / std::max(1, std::min(t + 1, T - 1) - std::max(t - 1, 0));
      c[size_t(t) * 4 + f] = p.y() - floor < 0.05 && speed < 0.5 ? 1.0 : 0.0;
    }
  return c;
}

}  // namespace nrmf::tto
