// In-betweening baselines and the prior-driven refinement.
#include "host/tto/inbetween.hpp"

#include <algorithm>
#include <chrono>

#include "kernels/error.hpp"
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

PriorOptions inbetween_prior_defaults() {
  PriorOptions p;
  p.weights.rotation = 0, p.rotation_fit_iterations = 0;
  p.weights.window = 0, p.window_stride = 2, p.window_reframe = 30;
  p.weights.trajectory = 0;  // moved L2P by under 0.001 at gaps 30 and 45 (docs/method.md)
  // On the disjoint tuning part at gap 30 alone 0.2463 against smoothness' 0.2406, with the
  // library 0.0952 as the library alone: a denoiser does not fill a gap.
  p.weights.score = 0;
  return p;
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
  // Priors over windows judge only windows that hold unknown frames; the library matches the
  // known context of the whole motion.
  PriorTask task(model, fields);
  task.window_first = start - w0, task.window_last = end - w0;
  task.known = &m, task.gap_start = start, task.gap_end = end, task.gap_context = o.context, task.optimised_from = w0;
  set_prior_body(model, o.priors, v);
  PriorSet priors = make_priors(task, o.priors);
  Adam adam(v);
  auto energy = [&](PriorStage s, Gradient* gr) {
    double e = priors.rotations(v, gr, s);
    if (o.w_smooth > 0 || priors.on_positions(s)) {
      PositionTerms positions(v, gr != nullptr);
      if (o.w_smooth > 0) e += positions.smoothness(o.w_smooth);
      e += priors.positions(positions, s);
      positions.add_gradient(gr);
    }
    return e;
  };
  StageRun run("inbetween", o.iterations, PriorStage::Second, {o.lr_rotation, o.lr_root, 0.0, o.shared_scale});
  run.frozen = frozen, run.freeze_bones = true;
  if (o.progress) run.progress = [&](int done) { o.progress(done, o.iterations); };
  priors.begin_stage(v, PriorStage::Second);
  const StageReport stage = run_stage(run, v, adam, priors, energy);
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
