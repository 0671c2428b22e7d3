// Denoising by test-time optimisation: initialisation by IK, then Adam on the manifold.
#include "host/tto/denoise.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "kernels/projection/rmf_grad.hpp"
#include "host/tto/adam.hpp"
#include "host/tto/smoothing.hpp"
#include "kernels/error.hpp"
#include "kernels/mlp/evaluator.hpp"

namespace nrmf::tto {

using Eigen::Vector3d;

std::vector<double> median_bone_lengths(const Skeleton& s, const std::vector<Vector3d>& y, int frames, const std::vector<double>& visibility) {
  std::vector<double> out = s.bone_lengths();
  for (int j = 1; j < s.size(); ++j) {
    std::vector<double> d;
    for (int t = 0; t < frames; ++t) {
      const size_t a = size_t(t) * s.size() + j, b = size_t(t) * s.size() + s.parents[j];
      if (visibility.empty() || (visibility[a] > 0 && visibility[b] > 0)) d.push_back((y[a] - y[b]).norm());
    }
    if (d.empty()) continue;
    std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
    out[j] = d[d.size() / 2];
  }
  out[0] = 0;
  return out;
}

namespace {

// Hidden joints' values are never read, but a NaN there would still poison 0 * NaN in the sums.
std::vector<Vector3d> without_hidden(const std::vector<Vector3d>& y, const std::vector<double>& visibility) {
  std::vector<Vector3d> seen = y;
  for (size_t i = 0; i < seen.size() && !visibility.empty(); ++i)
    if (visibility[i] <= 0) seen[i].setZero();
  return seen;
}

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
    const Eigen::MatrixXd Jf = position_jacobian(s, root, rot);
    Eigen::MatrixXd A = Jf.leftCols(3 * J + 3);
    if (w)
      for (int i = 0; i < J; ++i) A.middleRows(3 * i, 3) *= std::sqrt(w[i]);
    Eigen::MatrixXd H = A.transpose() * A;
    const Eigen::VectorXd b = A.transpose() * e;
    H.diagonal().array() += lambda * (1.0 + H.diagonal().array());
    const Eigen::VectorXd dx = -H.ldlt().solve(b);
    std::vector<Quatd> q2(rot, rot + J);
    for (int k = 0; k < J; ++k) q2[k] = so3::canonical_hemisphere(so3::plus(rot[k], Vector3d(dx.segment<3>(L.rotation(k)))));
    const Vector3d r2 = root + dx.segment<3>(L.translation());
    Eigen::VectorXd e2;
    const double c2 = residual(r2, q2.data(), e2);
    if (c2 < cost) {
      std::copy(q2.begin(), q2.end(), rot);
      root = r2, e = e2, cost = c2;
      lambda = std::max(1e-6, lambda * 0.3);
    } else {
      lambda *= 10;
    }
  }
}

}  // namespace

Variables initialise_from_joints(const Skeleton& base, const std::vector<Vector3d>& y, int T, double sigma, int ik_iterations,
                                 const std::vector<double>& visibility, const std::vector<double>& bones,
                                 const std::vector<Vector3d>& warm_root, const std::vector<Quatd>& warm_rot) {
  const int J = base.size();
  Variables v;
  v.base = base;
  v.frames = T;
  // Bones from the smoothed joints: a length measured between two noisy points is biased upward
  // (by about 3 cm for a 10 cm bone at 4 cm noise), smoothing shrinks that bias.
  const std::vector<Vector3d> target = masked_gaussian_smooth(y, visibility, T, J, sigma);
  v.bone = bones.empty() ? median_bone_lengths(v.base, target, T, visibility) : bones;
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
  const int warm = std::min(T, int(warm_root.size()));
  for (int t = 0; t < warm; ++t) {
    v.root[t] = warm_root[t];
    std::copy_n(&warm_rot[size_t(t) * J], J, &v.rot[size_t(t) * J]);
  }
  for (int t0 = warm; t0 < T; t0 += kSegment) solve(t0, t0 == warm ? warm - 1 : t0 - kSegment, 4 * ik_iterations);
  const int segments = (T - warm + kSegment - 1) / kSegment;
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

namespace {

// One integrator step from every frame of the current motion, in one batch: the frame's velocity
// projected onto the velocity field's set, theta_{t+1} <- Pi_R(theta_t Exp(w_t / fps)). Each step
// starts from the current motion, not from the previous step, so nothing drifts (an open-loop
// rollout from the first frame moved 90-frame windows by 16 cm).
void integrator_refine(const Model& model, Variables& v, mlp::FieldEvaluator& pose, mlp::FieldEvaluator& vel) {
  const int T = v.frames, J = v.base.size(), JM = kModelledJoints;
  if (T < 2) return;
  std::vector<Quatd> theta(size_t(T - 1) * JM), next(theta.size());
  std::vector<Vector3d> omega(theta.size());
  for (int t = 0; t + 1 < T; ++t)
    for (int j = 0; j < JM; ++j) {
      theta[size_t(t) * JM + j] = v.rot[size_t(t) * J + j + 1];
      omega[size_t(t) * JM + j] = so3::minus(v.rot[size_t(t + 1) * J + j + 1], theta[size_t(t) * JM + j]) * model.fps;
    }
  ProjectionOptions po;
  po.max_iterations = 3;
  project_motion(vel, 1, theta.data(), nullptr, omega.data(), T - 1, model.fps, po);
  for (size_t k = 0; k < theta.size(); ++k) next[k] = so3::canonical_hemisphere(so3::plus(theta[k], Vector3d(omega[k] / model.fps)));
  project_poses(pose, next.data(), T - 1, po);
  for (int t = 1; t < T; ++t)
    for (int j = 0; j < JM; ++j) v.rot[size_t(t) * J + j + 1] = next[size_t(t - 1) * JM + j];
}

// Clips longer than o.window: overlapping windows, each a plain denoise with the clip's bones held,
// blended in the overlaps (root by lerp, rotations by slerp), the joints from the blended motion.
DenoiseResult denoise_windows(const Model& model, const std::vector<Vector3d>& y, int T, const DenoiseOptions& o) {
  const int J = model.skeleton.size(), step = o.window - o.overlap;
  DenoiseOptions each = o;
  each.window = std::numeric_limits<int>::max();
  each.lr_bone = 0;
  // The clip's bones, measured as initialise_from_joints measures a window's.
  if (each.bones.empty())
    each.bones = median_bone_lengths(model.skeleton, masked_gaussian_smooth(without_hidden(y, o.visibility), o.visibility, T, J, o.init_sigma), T,
                                     o.visibility);
  std::vector<int> starts;
  for (int s0 = 0;; s0 += step) {
    starts.push_back(std::min(s0, T - o.window));
    if (starts.back() + o.window >= T) break;
  }
  const int per_window = o.stage1_iterations + (o.stage2 ? o.stage2_iterations : 0);
  DenoiseResult r;
  r.motion.skeleton = model.skeleton.with_bone_lengths(each.bones);
  r.motion.fps = model.fps;
  r.motion.frames = T;
  r.motion.root.assign(T, Vector3d::Zero());
  r.motion.local.assign(size_t(T) * J, Quatd::identity());
  for (size_t k = 0; k < starts.size(); ++k) {
    const int a = starts[k], b = a + o.window;
    const std::vector<Vector3d> part(y.begin() + long(a) * J, y.begin() + long(b) * J);
    if (!o.visibility.empty()) each.visibility.assign(o.visibility.begin() + long(a) * J, o.visibility.begin() + long(b) * J);
    if (o.progress) each.progress = [&, k](int done, int) { o.progress(int(k) * per_window + done, int(starts.size()) * per_window); };
    // The overlap starts from the previous window's solution, so both windows settle on the same
    // branch there (twists the joints do not constrain would otherwise differ and blend badly).
    const int prev_end = k == 0 ? a : starts[k - 1] + o.window;
    each.warm_root.assign(r.motion.root.begin() + a, r.motion.root.begin() + prev_end);
    each.warm_rot.assign(r.motion.local.begin() + long(a) * J, r.motion.local.begin() + long(prev_end) * J);
    const DenoiseResult w = denoise(model, part, o.window, each);
    // Frames already written by the previous window blend towards this one across the overlap.
    for (int t = a; t < b; ++t) {
      const double u = t < prev_end ? (double(t - a) + 0.5) / double(prev_end - a) : 1.0;
      r.motion.root[t] = (1 - u) * r.motion.root[t] + u * w.motion.root[t - a];
      for (int j = 0; j < J; ++j) {
        Quatd& q = r.motion.local[size_t(t) * J + j];
        q = u >= 1.0 ? w.motion.local[size_t(t - a) * J + j] : so3::canonical_hemisphere(so3::slerp(q, w.motion.local[size_t(t - a) * J + j], u));
      }
    }
    for (StageReport s : w.stages) {
      s.name += " (frames " + std::to_string(a) + ".." + std::to_string(b - 1) + ")";
      r.stages.push_back(s);
    }
    r.energy_initial += w.energy_initial, r.energy_final += w.energy_final;
    r.seconds_init += w.seconds_init, r.seconds_stage1 += w.seconds_stage1, r.seconds_stage2 += w.seconds_stage2;
  }
  r.joints = r.motion.joint_positions();
  return r;
}

}  // namespace

DenoiseResult denoise(const Model& model, const std::vector<Vector3d>& y, int T, const DenoiseOptions& o) {
  if (T < 3) throw Error("denoise needs at least 3 frames");
  if (o.overlap < 2 || o.window < 2 * o.overlap) throw Error("denoise: the window must hold at least two overlaps of at least 2 frames");
  if (y.size() != size_t(T) * size_t(model.skeleton.size())) throw Error("denoise: the joints do not hold frames x 22 positions");
  if (!o.visibility.empty() && o.visibility.size() != y.size()) throw Error("denoise: the visibility mask does not match the joints");
  if (!o.bones.empty() && o.bones.size() != size_t(model.skeleton.size())) throw Error("denoise: fixed bone lengths need one per joint");
  for (size_t i = 0; i < y.size(); ++i)
    if (!y[i].allFinite() && (o.visibility.empty() || o.visibility[i] > 0)) throw Error("denoise: the input holds non-finite joint positions");
  if (T > o.window) return denoise_windows(model, y, T, o);
  const std::vector<Vector3d> seen = without_hidden(y, o.visibility);
  const auto t0 = std::chrono::steady_clock::now();
  if (o.warm_rot.size() != o.warm_root.size() * size_t(model.skeleton.size())) throw Error("denoise: the warm start needs 22 rotations per frame");
  Variables v = initialise_from_joints(model.skeleton, seen, T, o.init_sigma, o.ik_iterations, o.visibility, o.bones, o.warm_root, o.warm_rot);
  const auto t1 = std::chrono::steady_clock::now();

  double floor = 0;
  std::vector<double> contact;
  if (o.w_contact > 0 || o.w_penetration > 0) contact = foot_contacts(to_motion(v, model.fps).joint_positions(), T, model.fps, floor);
  auto pose = o.fields(model.field(FieldKind::Pose), FieldKind::Pose);
  auto vel = o.fields(model.field(FieldKind::Velocity), FieldKind::Velocity);
  auto acc = o.fields(model.field(FieldKind::Acceleration), FieldKind::Acceleration);
  Adam adam(v);
  const AdamRates rates{o.lr_rotation, o.lr_root, o.lr_bone, o.shared_scale};
  Gradient g(v);
  auto energy = [&](bool stage2, Gradient* gr) {
    PositionTerms positions(v, gr != nullptr);
    double e = positions.joints(seen, o.visibility);
    if (o.w_smooth > 0) e += positions.smoothness(o.w_smooth);
    if (o.w_contact > 0) e += positions.foot_contact(contact, o.w_contact);
    if (o.w_penetration > 0) e += positions.floor_penetration(floor, o.w_penetration);
    positions.add_gradient(gr);
    if (o.use_priors) {
      e += pose_prior(*pose, v, o.w_pose, gr);
      if (stage2) {
        e += velocity_prior(*vel, v, o.w_velocity, model.fps, gr);
        e += acceleration_prior(*acc, v, o.w_acceleration, model.fps, gr);
      }
    }
    return e;
  };
  DenoiseResult r;
  r.energy_initial = energy(o.stage2, nullptr);
  r.stages.push_back({"denoise stage I"});
  for (int it = 0; it < o.stage1_iterations; ++it) {
    g.clear();
    r.stages.back().record(energy(false, &g));
    adam.step(v, g, rates);
    if (o.progress) o.progress(it + 1, o.stage1_iterations + (o.stage2 ? o.stage2_iterations : 0));
  }
  r.stages.back().finish();
  const auto t2 = std::chrono::steady_clock::now();
  if (o.stage2) {
    r.stages.push_back({"denoise stage II"});
    for (int it = 0; it < o.stage2_iterations; ++it) {
      g.clear();
      r.stages.back().record(energy(true, &g));
      adam.step(v, g, rates);
      if (o.refine_every > 0 && (it + 1) % o.refine_every == 0 && it + 1 < o.stage2_iterations) integrator_refine(model, v, *pose, *vel);
      if (o.progress) o.progress(o.stage1_iterations + it + 1, o.stage1_iterations + o.stage2_iterations);
    }
    r.stages.back().finish();
  }
  const auto t3 = std::chrono::steady_clock::now();
  r.energy_final = energy(o.stage2, nullptr);
  r.motion = to_motion(v, model.fps);
  r.joints = r.motion.joint_positions();
  r.seconds_init = std::chrono::duration<double>(t1 - t0).count();
  r.seconds_stage1 = std::chrono::duration<double>(t2 - t1).count();
  r.seconds_stage2 = std::chrono::duration<double>(t3 - t2).count();
  return r;
}

}  // namespace nrmf::tto
