// TTO energies and their gradients: FK Jacobian transposes for position terms, the fields' input
// gradients mapped through Log/right Jacobians for the motion priors.
#include "host/tto/energies.hpp"

#include "kernels/fields/field_kind.hpp"
#include "kernels/projection/rmf_grad.hpp"

namespace nrmf::tto {

using Eigen::Vector3d;
constexpr int JM = kModelledJoints;

Motion to_motion(const Variables& v, double fps) {
  Motion m;
  m.skeleton = v.skeleton();
  m.fps = fps;
  m.frames = v.frames;
  m.root = v.root;
  m.local = v.rot;
  return m;
}

Gradient::Gradient(const Variables& v) : root(v.frames), rot(size_t(v.frames) * v.base.size()), bone(v.base.size()) { clear(); }
void Gradient::add(const Gradient& o, double w) {
  for (size_t k = 0; k < rot.size(); ++k) rot[k] += w * o.rot[k];
  for (size_t k = 0; k < root.size(); ++k) root[k] += w * o.root[k];
  for (size_t k = 0; k < bone.size(); ++k) bone[k] += w * o.bone[k];
}

void Gradient::clear() {
  for (auto& x : root) x.setZero();
  for (auto& x : rot) x.setZero();
  for (auto& x : bone) x = 0;
}

namespace {

Quatd modelled(const Variables& v, int t, int j) { return v.rot[size_t(t) * v.base.size() + j + 1]; }

// The body-frame gradient of a quaternion input, following the w >= 0 feature convention.
Vector3d quat_input_gradient(const Quatd& q, const float* g) {
  const double s = q.w < 0 ? -1.0 : 1.0;
  return body_gradient(q, Quatd{s * g[0], s * g[1], s * g[2], s * g[3]});
}

}  // namespace

namespace {

// Frames run in parallel; per-frame results are summed in frame order afterwards, so every
// thread count gives the same bits (the determinism contract of docs/robustness.md).
template <typename F>
void for_frames(int T, F f) {
#pragma omp parallel for schedule(static) if (T >= 32)
  for (int t = 0; t < T; ++t) f(t);
}

double sum(const std::vector<double>& e) {
  double s = 0;
  for (double x : e) s += x;
  return s;
}

}  // namespace

PositionTerms::PositionTerms(const Variables& v, bool want_gradient)
    : v_(v), s_(v.skeleton()), P_(size_t(v.frames) * s_.size()), G_(P_.size()), grad_(want_gradient) {
  forward_kinematics(s_, v.frames, v.root.data(), v.rot.data(), P_.data(), G_.data());
  if (grad_) dEdp_.assign(P_.size(), Vector3d::Zero());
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

double PositionTerms::reprojection(const Camera& cam, const std::vector<double>& kp, double w) {
  return per_joint(w, [&](size_t k, const Vector3d& p, Vector3d& d) {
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
  return p.cost(windows, P_.data(), w, grad_ ? dEdp_.data() : nullptr);
}

WindowTerm::WindowTerm(const WindowPrior& prior, bool wanted, double w, int stride) : prior_(prior), w_(w), stride_(stride) {
  if (wanted && !prior.empty() && w > 0 && stride > 0) evaluator_.emplace(prior);
}

void WindowTerm::reframe(const Variables& v, double fps, int first, int last) {
  if (!on()) return;
  const std::vector<Vector3d> p = to_motion(v, fps).joint_positions();
  windows_.clear();
  for (const WindowFrame& f : window_frames(prior_, p.data(), v.frames, stride_))
    if (f.start < last && f.start + prior_.length > first) windows_.push_back(f);
}

double WindowTerm::add(PositionTerms& p) { return on() ? p.window_prior(*evaluator_, windows_, w_) : 0.0; }

// J^T dEdp for every frame, bone gradients summed in frame order.
void PositionTerms::add_gradient(Gradient* g) const {
  if (!g || !grad_) return;
  const int J = s_.size(), T = v_.frames;
  std::vector<double> bone(size_t(T) * J, 0.0);
  for_frames(T, [&](int t) {
    const size_t at = size_t(t) * J;
    add_position_gradient(s_, &P_[at], &G_[at], &dEdp_[at], &g->rot[at], g->root[t], &bone[at]);
  });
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

namespace {

// Energy of the field values under the penalty; for the square, each sample's input gradient row
// (D floats) is scaled by 2 f so that the rows are d(f^2)/dx.
double penalise(PriorPenalty p, const std::vector<float>& f, std::vector<float>& gx, int D, double w) {
  double e = 0;
  for (size_t t = 0; t < f.size(); ++t) {
    if (p == PriorPenalty::Squared) {
      for (int d = 0; d < D; ++d) gx[t * size_t(D) + size_t(d)] *= 2 * f[t];
      e += w * double(f[t]) * f[t];
    } else {
      e += w * f[t];
    }
  }
  return e;
}

}  // namespace

double pose_prior(mlp::FieldEvaluator& pose, const Variables& v, double w, Gradient* g, PriorPenalty p) {
  const int T = v.frames, J = v.base.size(), D = JM * 4;
  std::vector<float> x(size_t(T) * D), f(T), gx(size_t(T) * D);
  for_frames(T, [&](int t) { field_features(FieldKind::Pose, &v.rot[size_t(t) * J + 1], nullptr, nullptr, 1.0, &x[size_t(t) * D]); });
  pose.forward_grad(x.data(), T, f.data(), gx.data());
  const double e = penalise(p, f, gx, D, w);
  if (g)
    for_frames(T, [&](int t) {
      for (int j = 0; j < JM; ++j) g->rot[size_t(t) * J + j + 1] += w * quat_input_gradient(modelled(v, t, j), &gx[size_t(t) * D + j * 4]);
    });
  return e;
}

double rotation_prior_energy(const RotationPrior& p, const Variables& v, double w, Gradient* g) {
  const int T = v.frames, J = v.base.size();
  if (p.empty() || w == 0) return 0;
  std::vector<double> e(T);
  for_frames(T, [&](int t) {
    Vector3d d[kCanonicalJoints];
    e[t] = w * rotation_prior_cost(p, &v.rot[size_t(t) * J], g ? d : nullptr);
    if (g)
      for (int j = 1; j < kCanonicalJoints; ++j) g->rot[size_t(t) * J + j] += w * d[j];
  });
  return sum(e);
}

namespace {

// phi_tj = Log(q_tj^-1 q_{t+1,j}) and the two Jacobians of phi with respect to right perturbations
// of q_t (-Jr^-1(-phi), which is -Jr^-1(phi)^T) and q_{t+1} (Jr^-1(phi)).
struct Step {
  Vector3d phi;
  Eigen::Matrix3d d_prev, d_next;
};

std::vector<Step> steps(const Variables& v) {
  std::vector<Step> s(size_t(std::max(0, v.frames - 1)) * JM);
  for_frames(v.frames - 1, [&](int t) {
    for (int j = 0; j < JM; ++j) {
      Step& st = s[size_t(t) * JM + j];
      st.phi = so3::minus(modelled(v, t + 1, j), modelled(v, t, j));
      st.d_next = so3::right_jacobian_inverse(st.phi);
      st.d_prev = -st.d_next.transpose();
    }
  });
  return s;
}

// A prior over windows of K consecutive frames: sample t's gradient with respect to frame t + o
// is c[(t K + o) JM + j]; each frame gathers its K contributions in a fixed order, so frames can
// be written in parallel without two threads adding into one frame.
void gather_window_gradients(const Variables& v, int samples, int K, const std::vector<Vector3d>& c, double w, Gradient* g) {
  const int J = v.base.size();
  for_frames(v.frames, [&](int u) {
    for (int o = 0; o < K; ++o) {
      const int t = u - o;
      if (t < 0 || t >= samples) continue;
      for (int j = 0; j < JM; ++j) g->rot[size_t(u) * J + j + 1] += w * c[(size_t(t) * K + o) * JM + j];
    }
  });
}

double velocity_on(const std::vector<Step>& st, mlp::FieldEvaluator& vel, const Variables& v, double w, double fps, Gradient* g,
                   PriorPenalty p) {
  const int T = v.frames - 1, J = v.base.size(), D = JM * 7;
  if (T <= 0) return 0;
  std::vector<float> x(size_t(T) * D), f(T), gx(size_t(T) * D);
  for_frames(T, [&](int t) {
    Vector3d w_t[JM];
    for (int j = 0; j < JM; ++j) w_t[j] = st[size_t(t) * JM + j].phi * fps;  // w = phi fps
    field_features(FieldKind::Velocity, &v.rot[size_t(t) * J + 1], w_t, nullptr, fps, &x[size_t(t) * D]);
  });
  vel.forward_grad(x.data(), T, f.data(), gx.data());
  const double e = penalise(p, f, gx, D, w);
  if (g) {
    std::vector<Vector3d> c(size_t(T) * 2 * JM);
    for_frames(T, [&](int t) {
      for (int j = 0; j < JM; ++j) {
        const float* gj = &gx[size_t(t) * D + j * 7];
        const Step& s = st[size_t(t) * JM + j];
        const Vector3d gphi(gj[4], gj[5], gj[6]);
        c[(size_t(t) * 2) * JM + j] = s.d_prev.transpose() * gphi + quat_input_gradient(modelled(v, t, j), gj);
        c[(size_t(t) * 2 + 1) * JM + j] = s.d_next.transpose() * gphi;
      }
    });
    gather_window_gradients(v, T, 2, c, w, g);
  }
  return e;
}

double acceleration_on(const std::vector<Step>& st, mlp::FieldEvaluator& acc, const Variables& v, double w, double fps, Gradient* g,
                       PriorPenalty p) {
  const int T = v.frames - 2, J = v.base.size(), D = JM * 10;
  if (T <= 0) return 0;
  std::vector<float> x(size_t(T) * D), f(T), gx(size_t(T) * D);
  for_frames(T, [&](int t) {
    Vector3d w_t[JM], a_t[JM];
    for (int j = 0; j < JM; ++j) {
      // w_t = phi_t fps and a_t = (phi_{t+1} - phi_t) fps^2.
      w_t[j] = st[size_t(t) * JM + j].phi * fps;
      a_t[j] = (st[size_t(t + 1) * JM + j].phi - st[size_t(t) * JM + j].phi) * fps * fps;
    }
    field_features(FieldKind::Acceleration, &v.rot[size_t(t) * J + 1], w_t, a_t, fps, &x[size_t(t) * D]);
  });
  acc.forward_grad(x.data(), T, f.data(), gx.data());
  const double e = penalise(p, f, gx, D, w);
  if (g) {
    std::vector<Vector3d> c(size_t(T) * 3 * JM);
    for_frames(T, [&](int t) {
      for (int j = 0; j < JM; ++j) {
        const float* gj = &gx[size_t(t) * D + j * 10];
        const Vector3d gw(gj[4], gj[5], gj[6]), ga(gj[7], gj[8], gj[9]);
        const Vector3d g0 = gw - ga, g1 = ga;  // dE/dphi_t, dE/dphi_{t+1}
        const Step& s0 = st[size_t(t) * JM + j];
        const Step& s1 = st[size_t(t + 1) * JM + j];
        c[(size_t(t) * 3) * JM + j] = s0.d_prev.transpose() * g0 + quat_input_gradient(modelled(v, t, j), gj);
        c[(size_t(t) * 3 + 1) * JM + j] = s0.d_next.transpose() * g0 + s1.d_prev.transpose() * g1;
        c[(size_t(t) * 3 + 2) * JM + j] = s1.d_next.transpose() * g1;
      }
    });
    gather_window_gradients(v, T, 3, c, w, g);
  }
  return e;
}

}  // namespace

double motion_priors(mlp::FieldEvaluator* vel, double w_vel, mlp::FieldEvaluator* acc, double w_acc, const Variables& v, double fps,
                     Gradient* g, PriorPenalty p) {
  if ((!vel || w_vel == 0) && (!acc || w_acc == 0)) return 0;
  const std::vector<Step> st = steps(v);
  double e = 0;
  if (vel && w_vel != 0) e += velocity_on(st, *vel, v, w_vel, fps, g, p);
  if (acc && w_acc != 0) e += acceleration_on(st, *acc, v, w_acc, fps, g, p);
  return e;
}

double velocity_prior(mlp::FieldEvaluator& vel, const Variables& v, double w, double fps, Gradient* g, PriorPenalty p) {
  return motion_priors(&vel, w, nullptr, 0, v, fps, g, p);
}

double acceleration_prior(mlp::FieldEvaluator& acc, const Variables& v, double w, double fps, Gradient* g, PriorPenalty p) {
  return motion_priors(nullptr, 0, &acc, w, v, fps, g, p);
}

}  // namespace nrmf::tto
