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

// Positions and global rotations of every frame (what the position gradients need).
struct Kinematics {
  std::vector<Vector3d> P;
  std::vector<Quatd> G;
};

Kinematics kinematics(const Variables& v, const Skeleton& s) {
  Kinematics k{std::vector<Vector3d>(size_t(v.frames) * s.size()), std::vector<Quatd>(size_t(v.frames) * s.size())};
  forward_kinematics(s, v.frames, v.root.data(), v.rot.data(), k.P.data(), k.G.data());
  return k;
}

// Adds J^T r for frame t, r being dE/dp (J vectors).
void add_frame_gradient(const Kinematics& k, const Skeleton& s, int t, const Vector3d* dEdp, Gradient* g) {
  const size_t at = size_t(t) * s.size();
  add_position_gradient(s, &k.P[at], &k.G[at], dEdp, &g->rot[at], g->root[t], g->bone.data());
}

Quatd modelled(const Variables& v, int t, int j) { return v.rot[size_t(t) * v.base.size() + j + 1]; }

// The body-frame gradient of a quaternion input, following the w >= 0 feature convention.
Vector3d quat_input_gradient(const Quatd& q, const float* g) {
  const double s = q.w < 0 ? -1.0 : 1.0;
  return body_gradient(q, Quatd{s * g[0], s * g[1], s * g[2], s * g[3]});
}

}  // namespace

namespace {

// Energies that are a sum over (frame, joint) of a cost of the joint's position: cost(k, p, dEdp)
// returns the term and writes its gradient with respect to p.
template <typename Cost>
double position_term(const Variables& v, Gradient* g, Cost cost) {
  const Skeleton s = v.skeleton();
  const int J = s.size();
  const Kinematics k = kinematics(v, s);
  double e = 0;
  std::vector<Vector3d> d(J);
  for (int t = 0; t < v.frames; ++t) {
    for (int i = 0; i < J; ++i) {
      d[i].setZero();
      e += cost(size_t(t) * J + i, k.P[size_t(t) * J + i], d[i]);
    }
    if (g) add_frame_gradient(k, s, t, d.data(), g);
  }
  return e;
}

}  // namespace

double joints_energy(const Variables& v, const std::vector<Vector3d>& y, const std::vector<double>& mask, Gradient* g) {
  return position_term(v, g, [&](size_t k, const Vector3d& p, Vector3d& d) {
    const double m = mask.empty() ? 1.0 : mask[k];
    d = m * (p - y[k]);
    return 0.5 * m * (p - y[k]).squaredNorm();
  });
}

double reprojection_energy(const Variables& v, const Camera& cam, const std::vector<double>& kp, Gradient* g) {
  return position_term(v, g, [&](size_t k, const Vector3d& p, Vector3d& d) {
    const double c = kp[3 * k + 2];
    if (c <= 0 || cam.to_camera(p).z() <= 1e-6) return 0.0;
    const Eigen::Vector2d r = cam.project(p) - Eigen::Vector2d(kp[3 * k], kp[3 * k + 1]);
    d = c * cam.project_jacobian(p).transpose() * r;
    return 0.5 * c * r.squaredNorm();
  });
}

double smoothness(const Variables& v, double w, Gradient* g) {
  const Skeleton s = v.skeleton();
  const int J = s.size(), T = v.frames;
  const Kinematics k = kinematics(v, s);
  const auto& P = k.P;
  double e = 0;
  std::vector<Vector3d> dEdp(size_t(T) * J, Vector3d::Zero());
  for (int t = 1; t + 1 < T; ++t)
    for (int i = 0; i < J; ++i) {
      const Vector3d a = P[size_t(t + 1) * J + i] - 2 * P[size_t(t) * J + i] + P[size_t(t - 1) * J + i];
      e += 0.5 * w * a.squaredNorm();
      dEdp[size_t(t + 1) * J + i] += w * a;
      dEdp[size_t(t) * J + i] -= 2 * w * a;
      dEdp[size_t(t - 1) * J + i] += w * a;
    }
  if (g)
    for (int t = 0; t < T; ++t) add_frame_gradient(k, s, t, &dEdp[size_t(t) * J], g);
  return e;
}

double pose_prior(mlp::FieldEvaluator& pose, const Variables& v, double w, Gradient* g) {
  const int T = v.frames, J = v.base.size(), D = JM * 4;
  std::vector<float> x(size_t(T) * D), f(T), gx(size_t(T) * D);
  for (int t = 0; t < T; ++t) field_features(FieldKind::Pose, &v.rot[size_t(t) * J + 1], nullptr, nullptr, 1.0, &x[size_t(t) * D]);
  pose.forward_grad(x.data(), T, f.data(), gx.data());
  double e = 0;
  for (int t = 0; t < T; ++t) {
    e += w * f[t];
    if (g)
      for (int j = 0; j < JM; ++j) g->rot[size_t(t) * J + j + 1] += w * quat_input_gradient(modelled(v, t, j), &gx[size_t(t) * D + j * 4]);
  }
  return e;
}

namespace {

// phi_tj = Log(q_tj^-1 q_{t+1,j}) and the two Jacobians of phi with respect to right perturbations
// of q_t (-Jr^-1(-phi)) and q_{t+1} (Jr^-1(phi)).
struct Step {
  Vector3d phi;
  Eigen::Matrix3d d_prev, d_next;
};

std::vector<Step> steps(const Variables& v) {
  std::vector<Step> s(size_t(std::max(0, v.frames - 1)) * JM);
  for (int t = 0; t + 1 < v.frames; ++t)
    for (int j = 0; j < JM; ++j) {
      Step& st = s[size_t(t) * JM + j];
      st.phi = so3::minus(modelled(v, t + 1, j), modelled(v, t, j));
      st.d_next = so3::right_jacobian_inverse(st.phi);
      st.d_prev = -so3::right_jacobian_inverse<double>(-st.phi);
    }
  return s;
}

}  // namespace

double velocity_prior(mlp::FieldEvaluator& vel, const Variables& v, double w, double fps, Gradient* g) {
  const int T = v.frames - 1, J = v.base.size(), D = JM * 7;
  if (T <= 0) return 0;
  const auto st = steps(v);
  std::vector<float> x(size_t(T) * D), f(T), gx(size_t(T) * D);
  std::vector<Vector3d> w_t(JM);
  for (int t = 0; t < T; ++t) {
    for (int j = 0; j < JM; ++j) w_t[j] = st[size_t(t) * JM + j].phi * fps;  // w = phi fps
    field_features(FieldKind::Velocity, &v.rot[size_t(t) * J + 1], w_t.data(), nullptr, fps, &x[size_t(t) * D]);
  }
  vel.forward_grad(x.data(), T, f.data(), gx.data());
  double e = 0;
  for (int t = 0; t < T; ++t) {
    e += w * f[t];
    if (!g) continue;
    for (int j = 0; j < JM; ++j) {
      const float* gj = &gx[size_t(t) * D + j * 7];
      const Step& s = st[size_t(t) * JM + j];
      const Vector3d gphi(gj[4], gj[5], gj[6]);
      g->rot[size_t(t) * J + j + 1] += w * (s.d_prev.transpose() * gphi + quat_input_gradient(modelled(v, t, j), gj));
      g->rot[size_t(t + 1) * J + j + 1] += w * (s.d_next.transpose() * gphi);
    }
  }
  return e;
}

double acceleration_prior(mlp::FieldEvaluator& acc, const Variables& v, double w, double fps, Gradient* g) {
  const int T = v.frames - 2, J = v.base.size(), D = JM * 10;
  if (T <= 0) return 0;
  const auto st = steps(v);
  std::vector<float> x(size_t(T) * D), f(T), gx(size_t(T) * D);
  std::vector<Vector3d> w_t(JM), a_t(JM);
  for (int t = 0; t < T; ++t) {
    for (int j = 0; j < JM; ++j) {
      // w_t = phi_t fps and a_t = (phi_{t+1} - phi_t) fps^2.
      w_t[j] = st[size_t(t) * JM + j].phi * fps;
      a_t[j] = (st[size_t(t + 1) * JM + j].phi - st[size_t(t) * JM + j].phi) * fps * fps;
    }
    field_features(FieldKind::Acceleration, &v.rot[size_t(t) * J + 1], w_t.data(), a_t.data(), fps, &x[size_t(t) * D]);
  }
  acc.forward_grad(x.data(), T, f.data(), gx.data());
  double e = 0;
  for (int t = 0; t < T; ++t) {
    e += w * f[t];
    if (!g) continue;
    for (int j = 0; j < JM; ++j) {
      const float* gj = &gx[size_t(t) * D + j * 10];
      const Vector3d gw(gj[4], gj[5], gj[6]), ga(gj[7], gj[8], gj[9]);
      const Vector3d g0 = gw - ga, g1 = ga;  // dE/dphi_t, dE/dphi_{t+1}
      const Step& s0 = st[size_t(t) * JM + j];
      const Step& s1 = st[size_t(t + 1) * JM + j];
      g->rot[size_t(t) * J + j + 1] += w * (s0.d_prev.transpose() * g0 + quat_input_gradient(modelled(v, t, j), gj));
      g->rot[size_t(t + 1) * J + j + 1] += w * (s0.d_next.transpose() * g0 + s1.d_prev.transpose() * g1);
      g->rot[size_t(t + 2) * J + j + 1] += w * (s1.d_next.transpose() * g1);
    }
  }
  return e;
}

}  // namespace nrmf::tto
