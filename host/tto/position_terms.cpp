// Energies of joint positions and their gradients (position_terms.hpp): one forward-kinematics
// pass, each term's dE/dp accumulated, one backward pass through the FK Jacobian transposes.
#include "host/tto/position_terms.hpp"

#include "host/tto/frame_parallel.hpp"
#include "host/tto/scene.hpp"

namespace nrmf::tto {

using Eigen::Vector3d;

PositionTerms::PositionTerms(const Variables& v, bool want_gradient)
    : v_(v), s_(v.skeleton()), P_(size_t(v.frames) * s_.size()), G_(P_.size()), grad_(want_gradient), own_body_(v.prior_bone.empty()) {
  forward_kinematics(s_, v.frames, v.root.data(), v.rot.data(), P_.data(), G_.data());
  if (grad_) dEdp_.assign(P_.size(), Vector3d::Zero());
}

void PositionTerms::prior_body() {
  if (own_body_ || !prior_P_.empty()) return;
  prior_s_ = v_.prior_skeleton();
  prior_P_.resize(P_.size()), prior_G_.resize(P_.size());
  forward_kinematics(prior_s_, v_.frames, v_.root.data(), v_.rot.data(), prior_P_.data(), prior_G_.data());
  if (grad_) prior_dEdp_.assign(P_.size(), Vector3d::Zero());
}

// A sum over (frame, joint) of w cost(k, p, d), cost returning the term and writing dcost/dp to d.
template <typename Cost>
double PositionTerms::per_joint(double w, Cost cost) {
  const int J = s_.size(), T = v_.frames;
  std::vector<double> e(T, 0.0);
  for_frames(T, [&](int t) {
    for (int i = 0; i < J; ++i) {
      const size_t k = size_t(t) * J + i;
      Vector3d d = Vector3d::Zero();
      e[t] += cost(k, P_[k], d);
      if (grad_) dEdp_[k] += w * d;
    }
  });
  return w * sum(e);
}

double PositionTerms::joints(const std::vector<Vector3d>& y, const std::vector<double>& mask, double w) {
  return per_joint(w, [&](size_t k, const Vector3d& p, Vector3d& d) {
    const double m = mask.empty() ? 1.0 : mask[k];
    d = m * (p - y[k]);
    return 0.5 * m * (p - y[k]).squaredNorm();
  });
}

double PositionTerms::reprojection(const Camera& fixed, const std::vector<double>& kp, double w, const std::vector<Camera>* per_frame) {
  const size_t J = size_t(s_.size());
  return per_joint(w, [&](size_t k, const Vector3d& p, Vector3d& d) {
    const Camera& cam = per_frame ? (*per_frame)[k / J] : fixed;
    const double c = kp[3 * k + 2];
    if (c <= 0 || cam.to_camera(p).z() <= 1e-6) return 0.0;
    const Eigen::Vector2d r = cam.project(p) - Eigen::Vector2d(kp[3 * k], kp[3 * k + 1]);
    d = c * cam.project_jacobian(p).transpose() * r;
    return 0.5 * c * r.squaredNorm();
  });
}

double PositionTerms::smoothness(double w) {
  const int J = s_.size(), T = v_.frames;
  // a_t = p_{t+1} - 2 p_t + p_{t-1} for 1 <= t <= T-2; frame u's gradient gathers w (a_{u-1} - 2 a_u + a_{u+1}).
  std::vector<Vector3d> a(size_t(T) * J, Vector3d::Zero());
  std::vector<double> e(T, 0.0);
  for_frames(T, [&](int t) {
    if (t < 1 || t + 1 >= T) return;
    for (int i = 0; i < J; ++i) {
      a[size_t(t) * J + i] = P_[size_t(t + 1) * J + i] - 2 * P_[size_t(t) * J + i] + P_[size_t(t - 1) * J + i];
      e[t] += 0.5 * w * a[size_t(t) * J + i].squaredNorm();
    }
  });
  if (grad_)
    for_frames(T, [&](int u) {
      for (int i = 0; i < J; ++i) {
        Vector3d d = -2 * w * a[size_t(u) * J + i];
        if (u > 0) d += w * a[size_t(u - 1) * J + i];
        if (u + 1 < T) d += w * a[size_t(u + 1) * J + i];
        dEdp_[size_t(u) * J + i] += d;
      }
    });
  return sum(e);
}

double PositionTerms::foot_contact(const std::vector<double>& contact, double w) {
  const int J = s_.size(), T = v_.frames;
  std::vector<double> e(T, 0.0);
  // Frame u's gradient gathers the steps (u-1, u) and (u, u+1), so frames can run in parallel.
  for_frames(T, [&](int u) {
    for (int f = 0; f < 4; ++f) {
      const int j = kFootJoints[f];
      auto step = [&](int t) {  // horizontal step from t to t + 1, weighted by both frames' contact
        const double c = contact[size_t(t) * 4 + f] * contact[size_t(t + 1) * 4 + f];
        Vector3d d = P_[size_t(t + 1) * J + j] - P_[size_t(t) * J + j];
        d.y() = 0;
        return std::pair<double, Vector3d>(c, d);
      };
      if (u + 1 < T) {
        const auto [c, d] = step(u);
        e[u] += 0.5 * w * c * d.squaredNorm();
        if (grad_) dEdp_[size_t(u) * J + j] -= w * c * d;
      }
      if (grad_ && u > 0) {
        const auto [c, d] = step(u - 1);
        dEdp_[size_t(u) * J + j] += w * c * d;
      }
    }
  });
  return sum(e);
}

double PositionTerms::floor_penetration(double floor, double w) {
  const int J = s_.size(), T = v_.frames;
  std::vector<double> e(T, 0.0);
  for_frames(T, [&](int t) {
    for (int j : kFootJoints) {
      const double below = floor - P_[size_t(t) * J + j].y();
      if (below <= 0) continue;
      e[t] += 0.5 * w * below * below;
      if (grad_) dEdp_[size_t(t) * J + j].y() -= w * below;
    }
  });
  return sum(e);
}

double PositionTerms::scene_penetration(const SceneSdf& scene, const std::vector<ScenePoint>& points, double w) {
  const int J = s_.size(), T = v_.frames;
  std::vector<double> e(T, 0.0);
  for_frames(T, [&](int t) {
    const Vector3d* P = &P_[size_t(t) * J];
    for (const ScenePoint& q : points) {
      Vector3d n;
      const double c = sphere_clearance(scene, q, P, grad_ ? &n : nullptr);
      if (c >= 0) continue;
      e[t] += 0.5 * w * c * c;
      if (!grad_) continue;
      // The sphere's centre interpolates its bone's ends.
      dEdp_[size_t(t) * J + q.parent] += (1 - q.s) * w * c * n;
      dEdp_[size_t(t) * J + q.child] += q.s * w * c * n;
    }
  });
  return sum(e);
}

double PositionTerms::scene_contact(const SceneSdf& scene, const std::vector<double>& contact, double w) {
  const int J = s_.size(), T = v_.frames;
  std::vector<double> e(T, 0.0);
  for_frames(T, [&](int t) {
    for (int f = 0; f < 4; ++f) {
      const double cw = contact[size_t(t) * 4 + f];
      if (cw <= 0) continue;
      const int j = kFootJoints[f];
      Vector3d n;
      const double c = scene.distance(P_[size_t(t) * J + j], grad_ ? &n : nullptr) - bone_radius(j);
      e[t] += 0.5 * w * cw * c * c;
      if (grad_) dEdp_[size_t(t) * J + j] += w * cw * c * n;
    }
  });
  return sum(e);
}

double PositionTerms::window_prior(WindowPriorEvaluator& p, const std::vector<WindowFrame>& windows, double w) {
  prior_body();
  if (own_body_) return p.cost(windows, P_.data(), w, grad_ ? dEdp_.data() : nullptr);
  return p.cost(windows, prior_P_.data(), w, grad_ ? prior_dEdp_.data() : nullptr);
}

double PositionTerms::trajectory(TrajectoryFieldEvaluator& f, const std::vector<WindowFrame>& windows, double w) {
  prior_body();
  if (own_body_) return f.cost(windows, P_.data(), w, grad_ ? dEdp_.data() : nullptr);
  return f.cost(windows, prior_P_.data(), w, grad_ ? prior_dEdp_.data() : nullptr);
}

double PositionTerms::prior_joints(const std::vector<Vector3d>& y, const std::vector<double>& mask, double w) {
  prior_body();
  if (own_body_) return joints(y, mask, w);
  double e = 0;
  for (size_t k = 0; k < prior_P_.size(); ++k) {
    const double m = mask.empty() ? 1.0 : mask[k];
    if (m == 0) continue;
    const Vector3d d = prior_P_[k] - y[k];
    e += 0.5 * m * d.squaredNorm();
    if (grad_) prior_dEdp_[k] += w * m * d;
  }
  return w * e;
}

// J^T dEdp for every frame, bone gradients summed in frame order.
void PositionTerms::add_gradient(Gradient* g) const {
  if (!g || !grad_) return;
  const int J = s_.size(), T = v_.frames;
  std::vector<double> bone(size_t(T) * J, 0.0);
  for_frames(T, [&](int t) {
    const size_t at = size_t(t) * J;
    add_position_gradient(s_, &P_[at], &G_[at], &dEdp_[at], &g->rot[at], g->root[t], &bone[at]);
  });
  // The prior body's lengths are fixed: its bone gradient is dropped.
  if (!prior_dEdp_.empty()) {
    std::vector<double> unused(size_t(T) * J, 0.0);
    for_frames(T, [&](int t) {
      const size_t at = size_t(t) * J;
      add_position_gradient(prior_s_, &prior_P_[at], &prior_G_[at], &prior_dEdp_[at], &g->rot[at], g->root[t], &unused[at]);
    });
  }
  for (int t = 0; t < T; ++t)
    for (int m = 0; m < J; ++m) g->bone[m] += bone[size_t(t) * J + m];
}

double joints_energy(const Variables& v, const std::vector<Vector3d>& y, const std::vector<double>& mask, Gradient* g) {
  PositionTerms p(v, g != nullptr);
  const double e = p.joints(y, mask);
  p.add_gradient(g);
  return e;
}

double reprojection_energy(const Variables& v, const Camera& cam, const std::vector<double>& kp, Gradient* g) {
  PositionTerms p(v, g != nullptr);
  const double e = p.reprojection(cam, kp);
  p.add_gradient(g);
  return e;
}

double smoothness(const Variables& v, double w, Gradient* g) {
  PositionTerms p(v, g != nullptr);
  const double e = p.smoothness(w);
  p.add_gradient(g);
  return e;
}

}  // namespace nrmf::tto
