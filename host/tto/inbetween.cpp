// In-betweening baselines and the prior-driven refinement.
#include "host/tto/inbetween.hpp"

#include <algorithm>
#include <chrono>

#include "host/tto/adam.hpp"
#include "host/tto/energies.hpp"
#include "kernels/error.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/projection/rmf_integrator.hpp"

namespace nrmf::tto {

void check_gap(const Motion& m, int start, int end) {
  if (start < 1 || end <= start || end > m.frames - 1)
    throw Error("gap " + std::to_string(start) + ":" + std::to_string(end) + " needs known frames on both sides of a " +
                std::to_string(m.frames) + "-frame motion (1 <= START < END <= " + std::to_string(m.frames - 1) + ")");
}

Motion slerp_inbetween(const Motion& m, int start, int end) {
  check_gap(m, start, end);
  Motion out = m;
  const int a = start - 1, b = end, J = m.joints();
  for (int t = start; t < end; ++t) {
    const double w = double(t - a) / double(b - a);
    out.root[t] = (1 - w) * m.root[a] + w * m.root[b];
    for (int j = 0; j < J; ++j) out.rotation(t, j) = so3::slerp(m.rotation(a, j), m.rotation(b, j), w);
  }
  return out;
}

Motion hold_inbetween(const Motion& m, int start, int end) {
  check_gap(m, start, end);
  Motion out = m;
  for (int t = start; t < end; ++t) {
    out.root[t] = m.root[start - 1];
    for (int j = 0; j < m.joints(); ++j) out.rotation(t, j) = m.rotation(start - 1, j);
  }
  return out;
}

Motion rollout_inbetween(const FieldSet& fields, const Motion& m, int start, int end) {
  Motion out = slerp_inbetween(m, start, end);
  if (start < 2) return out;
  constexpr int JM = kModelledJoints;
  std::vector<Quatd> theta0(JM);
  std::vector<Eigen::Vector3d> omega0(JM);
  for (int j = 0; j < JM; ++j) {
    theta0[j] = m.rotation(start - 1, j + 1);
    omega0[j] = so3::minus(m.rotation(start - 1, j + 1), m.rotation(start - 2, j + 1)) * fields.fps;
  }
  const Rollout r = integrate(fields, theta0.data(), omega0.data(), nullptr, end - start, IntegratorOptions{});
  const int a = start - 1, b = end;
  for (int t = start; t < end; ++t) {
    const double x = double(t - a) / double(b - a), u = x * x * (3 - 2 * x);
    for (int j = 0; j < JM; ++j)
      out.rotation(t, j + 1) =
          so3::canonical_hemisphere(so3::slerp(r.theta[size_t(t - a) * JM + j].normalized(), out.rotation(t, j + 1), u));
  }
  return out;
}

TaskResult nrmf_inbetween(const Model& model, const FieldSet& fields, const Motion& m, int start, int end, const InbetweenOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  Motion out = o.rollout_start ? rollout_inbetween(fields, m, start, end) : slerp_inbetween(m, start, end);
  // Optimise a window: the gap plus some known context on each side, which stays fixed.
  const int w0 = std::max(0, start - o.context), w1 = std::min(m.frames, end + o.context);
  const int J = m.joints();
  Variables v;
  v.base = m.skeleton;
  v.bone = m.skeleton.bone_lengths();
  v.frames = w1 - w0;
  v.root.assign(out.root.begin() + w0, out.root.begin() + w1);
  v.rot.assign(out.local.begin() + long(w0) * J, out.local.begin() + long(w1) * J);
  std::vector<bool> frozen(size_t(v.frames));
  for (int t = 0; t < v.frames; ++t) frozen[size_t(t)] = w0 + t < start || w0 + t >= end;
  Adam adam(v);
  const AdamRates rates{o.lr_rotation, o.lr_root, 0.0, o.shared_scale};
  Gradient g(v);
  // The window prior judges only windows that hold unknown frames; each window's canonical frame
  // follows the fill every window_reframe iterations (the fill moves far from its SLERP start).
  WindowTerm window(model.window_prior, o.priors.window, o.w_window, o.window_stride);
  std::vector<Eigen::Vector3d> matched;
  std::vector<double> matched_mask;
  const MotionLibrary* library = o.library ? o.library : model.motion_library.get();
  if (o.priors.library && library && o.w_library > 0 && !library->empty()) {
    const std::vector<Eigen::Vector3d> fill =
        library_fill(*library, m.joint_positions(), m.frames, start, end, o.context, o.library_k, o.library_spread, o.library_tension);
    if (!fill.empty()) {
      matched.assign(size_t(v.frames) * J, Eigen::Vector3d::Zero());
      matched_mask.assign(matched.size(), 0.0);
      for (int t = start; t < end; ++t)
        for (int i = 0; i < J; ++i) {
          matched[size_t(t - w0) * J + i] = fill[size_t(t - start) * J + i];
          matched_mask[size_t(t - w0) * J + i] = 1.0;
        }
    }
  }
  StageReport stage{"inbetween"};
  for (int it = 0; it < o.iterations; ++it) {
    if (window.on() && it % std::max(1, o.window_reframe) == 0) window.reframe(v, fields.fps, start - w0, end - w0);
    g.clear();
    double e = 0;
    if (o.priors.pose) e += pose_prior(fields[FieldKind::Pose], v, o.w_pose, &g);
    e += motion_priors(o.priors.velocity ? &fields[FieldKind::Velocity] : nullptr, o.w_velocity,
                       o.priors.acceleration ? &fields[FieldKind::Acceleration] : nullptr, o.w_acceleration, v, fields.fps, &g);
    if (o.w_smooth > 0 || window.on() || !matched.empty()) {
      PositionTerms positions(v, true);
      if (o.w_smooth > 0) e += positions.smoothness(o.w_smooth);
      if (!matched.empty()) e += positions.joints(matched, matched_mask, o.w_library);
      e += window.add(positions);
      positions.add_gradient(&g);
    }
    stage.record(e);
    adam.step(v, g, rates, frozen, true);
    if (o.progress) o.progress(it + 1, o.iterations);
  }
  stage.finish();
  for (int t = start; t < end; ++t) {
    out.root[t] = v.root[t - w0];
    for (int j = 0; j < J; ++j) out.rotation(t, j) = v.rot[size_t(t - w0) * J + j];
  }
  TaskResult r;
  r.energy_initial = stage.energy_start;
  r.energy_final = stage.energy_end;
  r.stages = {stage};
  r.motion = std::move(out);
  r.joints = r.motion.joint_positions();
  r.seconds_stage1 = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace nrmf::tto
