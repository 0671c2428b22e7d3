// The priors' energies on rotations (prior_energies.hpp): the fields' input gradients mapped
// through Log and right Jacobians onto right perturbations of every local rotation.
#include "host/tto/prior_energies.hpp"

#include "host/tto/frame_parallel.hpp"
#include "kernels/mlp/field_kind.hpp"
#include "kernels/projection/rmf_grad.hpp"

namespace nrmf::tto {

using Eigen::Vector3d;
constexpr int JM = kModelledJoints;

namespace {

Quatd modelled(const Variables& v, int t, int j) { return v.rot[size_t(t) * v.base.size() + j + 1]; }

// The body-frame gradient of a quaternion input, following the w >= 0 feature convention.
Vector3d quat_input_gradient(const Quatd& q, const float* g) {
  const double s = q.w < 0 ? -1.0 : 1.0;
  return body_gradient(q, Quatd{s * g[0], s * g[1], s * g[2], s * g[3]});
}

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

RotationSteps rotation_steps(const Variables& v) {
  RotationSteps s(size_t(std::max(0, v.frames - 1)) * JM);
  for_frames(v.frames - 1, [&](int t) {
    for (int j = 0; j < JM; ++j) {
      RotationStep& st = s[size_t(t) * JM + j];
      st.phi = so3::minus(modelled(v, t + 1, j), modelled(v, t, j));
      st.d_next = so3::right_jacobian_inverse(st.phi);
      st.d_prev = -st.d_next.transpose();
    }
  });
  return s;
}

namespace {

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

// A temporal field over windows of K frames: every sample's features (features(t, theta_t, x)),
// the field's values and input gradients, and each sample's gradient carried back to its K frames'
// rotations (back(t, j, dE/dx of joint j, c) writes frame t + o's part to c[o JM]).
template <int K, typename Features, typename Back>
double temporal_on(mlp::FieldEvaluator& field, FieldKind kind, const Variables& v, double w, Gradient* g, PriorPenalty p, Features features,
                   Back back) {
  const int T = v.frames - (K - 1), J = v.base.size(), in = field_in_dim(kind), D = JM * in;
  if (T <= 0) return 0;
  std::vector<float> x(size_t(T) * D), f(T), gx(size_t(T) * D);
  for_frames(T, [&](int t) { features(t, &v.rot[size_t(t) * J + 1], &x[size_t(t) * D]); });
  field.forward_grad(x.data(), T, f.data(), gx.data());
  const double e = penalise(p, f, gx, D, w);
  if (g) {
    std::vector<Vector3d> c(size_t(T) * K * JM);
    for_frames(T, [&](int t) {
      for (int j = 0; j < JM; ++j) back(t, j, &gx[size_t(t) * D + j * in], &c[size_t(t) * K * JM + j]);
    });
    gather_window_gradients(v, T, K, c, w, g);
  }
  return e;
}

double velocity_on(const RotationSteps& st, mlp::FieldEvaluator& vel, const Variables& v, double w, double fps, Gradient* g,
                   PriorPenalty p) {
  auto features = [&](int t, const Quatd* theta, float* x) {
    Vector3d w_t[JM];
    for (int j = 0; j < JM; ++j) w_t[j] = st[size_t(t) * JM + j].phi * fps;  // w = phi fps
    field_features(FieldKind::Velocity, theta, w_t, nullptr, fps, x);
  };
  auto back = [&](int t, int j, const float* gj, Vector3d* c) {
    const RotationStep& s = st[size_t(t) * JM + j];
    const Vector3d gphi(gj[4], gj[5], gj[6]);
    c[0] = s.d_prev.transpose() * gphi + quat_input_gradient(modelled(v, t, j), gj);
    c[JM] = s.d_next.transpose() * gphi;
  };
  return temporal_on<2>(vel, FieldKind::Velocity, v, w, g, p, features, back);
}

double acceleration_on(const RotationSteps& st, mlp::FieldEvaluator& acc, const Variables& v, double w, double fps, Gradient* g,
                       PriorPenalty p) {
  auto features = [&](int t, const Quatd* theta, float* x) {
    Vector3d w_t[JM], a_t[JM];
    for (int j = 0; j < JM; ++j) {
      // w_t = phi_t fps and a_t = (phi_{t+1} - phi_t) fps^2.
      w_t[j] = st[size_t(t) * JM + j].phi * fps;
      a_t[j] = (st[size_t(t + 1) * JM + j].phi - st[size_t(t) * JM + j].phi) * fps * fps;
    }
    field_features(FieldKind::Acceleration, theta, w_t, a_t, fps, x);
  };
  auto back = [&](int t, int j, const float* gj, Vector3d* c) {
    const Vector3d gw(gj[4], gj[5], gj[6]), ga(gj[7], gj[8], gj[9]);
    const Vector3d g0 = gw - ga, g1 = ga;  // dE/dphi_t, dE/dphi_{t+1}
    const RotationStep& s0 = st[size_t(t) * JM + j];
    const RotationStep& s1 = st[size_t(t + 1) * JM + j];
    c[0] = s0.d_prev.transpose() * g0 + quat_input_gradient(modelled(v, t, j), gj);
    c[JM] = s0.d_next.transpose() * g0 + s1.d_prev.transpose() * g1;
    c[2 * JM] = s1.d_next.transpose() * g1;
  };
  return temporal_on<3>(acc, FieldKind::Acceleration, v, w, g, p, features, back);
}

}  // namespace

double velocity_prior(mlp::FieldEvaluator& vel, const Variables& v, const RotationSteps& st, double w, double fps, Gradient* g,
                      PriorPenalty p) {
  return w == 0 ? 0.0 : velocity_on(st, vel, v, w, fps, g, p);
}

double acceleration_prior(mlp::FieldEvaluator& acc, const Variables& v, const RotationSteps& st, double w, double fps, Gradient* g,
                          PriorPenalty p) {
  return w == 0 ? 0.0 : acceleration_on(st, acc, v, w, fps, g, p);
}

double velocity_prior(mlp::FieldEvaluator& vel, const Variables& v, double w, double fps, Gradient* g, PriorPenalty p) {
  return w == 0 ? 0.0 : velocity_on(rotation_steps(v), vel, v, w, fps, g, p);
}

double acceleration_prior(mlp::FieldEvaluator& acc, const Variables& v, double w, double fps, Gradient* g, PriorPenalty p) {
  return w == 0 ? 0.0 : acceleration_on(rotation_steps(v), acc, v, w, fps, g, p);
}

}  // namespace nrmf::tto
