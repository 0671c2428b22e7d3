// Denoising by test-time optimisation (DESIGN §8): initialisation by IK (initialise.cpp), then
// Adam on the manifold in two stages; long clips in overlapping windows.
#include "host/tto/denoise.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "host/tto/body_scale.hpp"
#include "host/tto/classical_priors.hpp"
#include "host/tto/initialise.hpp"
#include "host/tto/langevin.hpp"
#include "host/tto/score_prior.hpp"
#include "host/tto/smoothing.hpp"
#include "kernels/error.hpp"
#include "kernels/projection/rmf_grad.hpp"
#include "kernels/projection/rmf_integrator.hpp"

namespace nrmf::tto {

using Eigen::Vector3d;

namespace {

// Hidden joints' values are never read, but a NaN there would still poison 0 * NaN in the sums.
std::vector<Vector3d> without_hidden(const std::vector<Vector3d>& y, const std::vector<double>& visibility) {
  std::vector<Vector3d> seen = y;
  for (size_t i = 0; i < seen.size() && !visibility.empty(); ++i)
    if (visibility[i] <= 0) seen[i].setZero();
  return seen;
}

// Whether the bones of the height chain are measured: every chain joint seen in at least half the
// frames (a clip with its legs hidden cannot tell the body's size).
bool height_chain_seen(const std::vector<double>& visibility, int T) {
  if (visibility.empty()) return true;
  for (int j : {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 12, 15}) {
    int seen = 0;
    for (int t = 0; t < T; ++t) seen += visibility[size_t(t) * kCanonicalJoints + size_t(j)] > 0;
    if (2 * seen < T) return false;
  }
  return true;
}

// The clip's joints smoothed as the IK start smooths them, and its bones measured from them as
// initialise_from_joints measures a window's.
std::vector<Vector3d> start_smoothing(const Model& model, const std::vector<Vector3d>& y, int T, const DenoiseOptions& o) {
  return masked_gaussian_smooth(without_hidden(y, o.visibility), o.visibility, T, model.skeleton.size(), o.init_sigma);
}
std::vector<double> measured_bones(const Model& model, const std::vector<Vector3d>& y, const std::vector<Vector3d>& smoothed, int T,
                                   const DenoiseOptions& o) {
  return median_bone_lengths(model.skeleton, smoothed, T, o.visibility,
                             o.debias_bones ? smoothed_bone_noise(model.skeleton, y, T, o.visibility, o.init_sigma) : 0.0);
}

// One integrator step from every frame of the current motion, in one batch: the frame's velocity
// projected onto the velocity field's set, theta_{t+1} <- Pi_R(theta_t Exp(w_t / fps)). Each step
// starts from the current motion, not from the previous step, so nothing drifts (an open-loop
// rollout from the first frame moved 90-frame windows by 16 cm).
void integrator_refine(const FieldSet& fields, Variables& v) {
  const int T = v.frames, J = v.base.size(), JM = kModelledJoints;
  const double fps = fields.fps;
  if (T < 2) return;
  std::vector<Quatd> theta(size_t(T - 1) * JM), next(theta.size());
  std::vector<Vector3d> omega(theta.size());
  for (int t = 0; t + 1 < T; ++t)
    for (int j = 0; j < JM; ++j) {
      theta[size_t(t) * JM + j] = v.rot[size_t(t) * J + j + 1];
      omega[size_t(t) * JM + j] = so3::minus(v.rot[size_t(t + 1) * J + j + 1], theta[size_t(t) * JM + j]) * fps;
    }
  ProjectionOptions po;
  po.max_iterations = 3;
  project_motion(fields[FieldKind::Velocity], FieldKind::Velocity, theta.data(), nullptr, omega.data(), T - 1, fps, po);
  pose_step(fields, theta.data(), omega.data(), T - 1, po, next.data());
  for (int t = 1; t < T; ++t)
    for (int j = 0; j < JM; ++j) v.rot[size_t(t) * J + j + 1] = next[size_t(t - 1) * JM + j];
}

// Clips longer than o.window: overlapping windows, each a plain denoise with the clip's bones held,
// blended in the overlaps (root by lerp, rotations by slerp), the joints from the blended motion.
TaskResult denoise_windows(const Model& model, const FieldSet& fields, const std::vector<Vector3d>& y, int T, const DenoiseOptions& o) {
  const int J = model.skeleton.size(), step = o.window - o.overlap;
  DenoiseOptions each = o;
  each.window = std::numeric_limits<int>::max();
  each.lr_bone = 0;
  const std::vector<Vector3d> smoothed = start_smoothing(model, y, T, o);
  if (each.bones.empty()) each.bones = measured_bones(model, y, smoothed, T, o);
  if (each.rest_offsets.empty() && o.fit_rest) each.rest_offsets = fit_rest_directions(model.skeleton, smoothed, T, o.visibility).offsets;
  std::vector<int> starts;
  for (int s0 = 0;; s0 += step) {
    starts.push_back(std::min(s0, T - o.window));
    if (starts.back() + o.window >= T) break;
  }
  const int per_window = o.stage1_iterations + (o.stage2 && second_stage_wanted(o.priors.use) ? o.stage2_iterations : 0);
  TaskResult r;
  Skeleton rest = model.skeleton;
  if (!each.rest_offsets.empty()) rest.offsets = each.rest_offsets;
  r.motion.skeleton = rest.with_bone_lengths(each.bones);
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
    const TaskResult w = denoise(model, fields, part, o.window, each);
    // Frames already written by the previous window blend towards this one across the overlap.
    for (int t = a; t < b; ++t) {
      const double u = t < prev_end ? (double(t - a) + 0.5) / double(prev_end - a) : 1.0;
      r.motion.root[t] = (1 - u) * r.motion.root[t] + u * w.motion.root[t - a];
      for (int j = 0; j < J; ++j) {
        Quatd& q = r.motion.local[size_t(t) * J + j];
        q = u >= 1.0 ? w.motion.local[size_t(t - a) * J + j]
                     : so3::canonical_hemisphere(so3::slerp(q, w.motion.local[size_t(t - a) * J + j], u));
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

TaskResult denoise(const Model& model, const FieldSet& fields, const std::vector<Vector3d>& y, int T, const DenoiseOptions& o) {
  if (T < 3) throw Error("denoise needs at least 3 frames");
  if (o.overlap < 2 || o.window < 2 * o.overlap) throw Error("denoise: the window must hold at least two overlaps of at least 2 frames");
  if (y.size() != size_t(T) * size_t(model.skeleton.size())) throw Error("denoise: the joints do not hold frames x 22 positions");
  if (!o.visibility.empty() && o.visibility.size() != y.size()) throw Error("denoise: the visibility mask does not match the joints");
  if (!o.bones.empty() && o.bones.size() != size_t(model.skeleton.size())) throw Error("denoise: fixed bone lengths need one per joint");
  for (size_t i = 0; i < y.size(); ++i)
    if (!y[i].allFinite() && (o.visibility.empty() || o.visibility[i] > 0))
      throw Error("denoise: the input holds non-finite joint positions");
  if (o.normalise_body_scale && !o.scene.scene && height_chain_seen(o.visibility, T)) {
    // The clip at the training subjects' size (bones as the task measures them), denoised, and
    // taken back: every metre-valued option with it.
    const double k = body_scale(model, o.bones.empty() ? measured_bones(model, y, start_smoothing(model, y, T, o), T, o) : o.bones);
    DenoiseOptions at = o;
    at.normalise_body_scale = false;
    if (std::abs(k - 1) < 1e-9) return denoise(model, fields, y, T, at);
    std::vector<Vector3d> yk(y);
    for (auto& p : yk) p *= k;
    for (auto& b : at.bones) b *= k;
    for (auto& r : at.rest_offsets) r *= k;
    for (auto& r : at.warm_root) r *= k;
    TaskResult r = denoise(model, fields, yk, T, at);
    for (auto& p : r.joints) p /= k;
    for (auto& p : r.motion.root) p /= k;
    for (auto& off : r.motion.skeleton.offsets) off /= k;
    return r;
  }
  if (T > o.window) return denoise_windows(model, fields, y, T, o);
  const std::vector<Vector3d> seen = without_hidden(y, o.visibility);
  const auto t0 = std::chrono::steady_clock::now();
  if (o.warm_rot.size() != o.warm_root.size() * size_t(model.skeleton.size()))
    throw Error("denoise: the warm start needs 22 rotations per frame");
  if (!o.rest_offsets.empty() && o.rest_offsets.size() != size_t(model.skeleton.size()))
    throw Error("denoise: fixed rest offsets need one per joint");
  Skeleton base = model.skeleton;
  if (!o.rest_offsets.empty()) base.offsets = o.rest_offsets;
  const WindowPrior& wp = model.window_prior;
  const bool use_window = window_prior_on(model, o.priors);
  const bool use_score = score_prior_on(model, o.priors);
  const double noise_var = use_window || use_score ? joint_noise_variance(model.skeleton, seen, T, o.visibility) : 0.0;
  const bool filtered = (use_window || use_score) && o.window_init && o.visibility.empty() && T >= wp.length;
  // The start: the window denoiser's filter of the joints at the measured noise with the score
  // prior, else the window prior's Wiener filter.
  const std::vector<Vector3d> target = filtered && use_score
                                           ? window_denoiser_smooth(model.window_denoiser, wp, seen, T, std::sqrt(noise_var))
                                       : filtered ? window_prior_smooth(wp, seen, T, noise_var)
                                                  : seen;
  Variables v = initialise_from_joints(base, target, T,
                                       {filtered ? 0.0 : o.init_sigma, o.ik_iterations, o.visibility, o.bones, o.warm_root, o.warm_rot,
                                        o.fit_rest && o.rest_offsets.empty(), o.debias_bones});
  if (o.fill_hidden && !o.visibility.empty() && !model.trajectory.empty() && fields.trajectory && T >= model.trajectory.length &&
      o.priors.use.has("trajectory")) {
    // The hidden joints sampled from the trajectory field with the seen ones clamped to their
    // smoothed values, the start's hidden joints under the first level's noise; then the IK again,
    // to every joint of the sample.
    const int J = model.skeleton.size();
    std::vector<Vector3d> p = to_motion(v, model.fps).joint_positions();
    const std::vector<Vector3d> smoothed = masked_gaussian_smooth(seen, o.visibility, T, J, o.init_sigma);
    std::vector<double> clamp(p.size(), 0.0);
    std::mt19937_64 rng(0x66696C6Cull);
    std::normal_distribution<double> n(0, o.fill.sigma_start);
    for (size_t i = 0; i < p.size(); ++i) {
      if (o.visibility[i] > 0)
        p[i] = smoothed[i], clamp[i] = 1;
      else
        p[i] += Vector3d(n(rng), n(rng), n(rng));
    }
    langevin_sample(model, fields, p, T, clamp, o.fill, rng());
    // The first start's bones and rest directions, measured on the seen joints, are kept.
    v = initialise_from_joints(v.base, p, T, {0.0, o.ik_iterations, {}, v.bone, o.warm_root, o.warm_rot, false, false});
  }
  if (o.score_fill_hidden && use_score && !o.visibility.empty() && T >= model.window_denoiser.length) {
    // The seen joints as measured, the hidden ones from the skeleton's start; filled, then the
    // seen ones denoised with the fill beside them, and the IK again to every joint.
    std::vector<Vector3d> p = to_motion(v, model.fps).joint_positions();
    for (size_t i = 0; i < p.size(); ++i)
      if (o.visibility[i] > 0) p[i] = seen[i];
    score_fill(model.window_denoiser, wp, p, T, o.visibility, std::sqrt(noise_var), o.score_fill, 0x73636F72ull);
    const std::vector<Vector3d> d = window_denoiser_filter(model.window_denoiser, wp, p, p, T, std::sqrt(noise_var), 1);
    for (size_t i = 0; i < p.size(); ++i)
      if (o.visibility[i] > 0) p[i] = d[i];
    v = initialise_from_joints(v.base, p, T, {0.0, o.ik_iterations, {}, v.bone, o.warm_root, o.warm_rot, false, false});
  }
  double floor = 0;
  std::vector<double> contact;
  if (o.w_contact > 0 || o.w_penetration > 0) contact = foot_contacts(to_motion(v, model.fps).joint_positions(), T, model.fps, floor);
  const SceneTerms scene(o.scene, o.scene.scene ? to_motion(v, model.fps).joint_positions() : std::vector<Vector3d>{}, T, model.fps);
  // The window prior weighs as a Gaussian posterior weighs it against data of this noise, each
  // frame about once over the overlapping windows.
  PriorTask task(model, fields, o.scene.scene != nullptr);
  task.window_weight = use_window ? o.priors.weights.window * noise_var * o.priors.window_stride / wp.length : 0.0;
  // The window denoiser holds the window Gaussian's Wiener filter and more: with every joint seen,
  // the Gaussian's own energy beside it cost 0.35 mm on the disjoint tuning part (14.67 against
  // 14.32 without it); where joints are hidden it stays (not measured there).
  if (use_score && o.visibility.empty() && !o.window_with_score) task.window_weight = 0.0;
  if (use_window || use_score) task.noise_sigma = std::sqrt(noise_var);
  if (!o.visibility.empty()) task.visibility = &o.visibility;
  TaskResult r;
  PriorOptions prior_options = o.priors;
  const bool hidden = std::any_of(o.visibility.begin(), o.visibility.end(), [](double w) { return w <= 0; });
  if (hidden && !o.trajectory_when_hidden) prior_options.weights.trajectory = 0;
  // Bones measured with joints hidden are guesses: the proportions they give are no reason to
  // judge the clip on another body (on the disjoint test part, 20 of 480 such fits lay beyond
  // kOwnBodyWithin of every training subject; no fit with every joint seen did).
  if (hidden) prior_options.training_body = false;
  PriorSet priors = start_priors(task, prior_options, v, r.stages);
  // The initialisation's time includes the fits within the fibre, as fit2d's does.
  const auto t1 = std::chrono::steady_clock::now();
  Adam adam(v);
  auto energy = [&](PriorStage s, Gradient* gr) {
    PositionTerms positions(v, gr != nullptr);
    double e = positions.joints(seen, o.visibility);
    if (o.w_smooth > 0) e += positions.smoothness(o.w_smooth);
    e += priors.positions(positions, s);
    if (o.w_contact > 0) e += positions.foot_contact(contact, o.w_contact);
    if (o.w_penetration > 0) e += positions.floor_penetration(floor, o.w_penetration);
    e += scene.add(positions);
    positions.add_gradient(gr);
    return e + priors.rotations(v, gr, s);
  };
  const bool stage2 = o.stage2 && priors.has_second_stage();
  const int total = o.stage1_iterations + (stage2 ? o.stage2_iterations : 0);
  StageRun run("denoise stage I", o.stage1_iterations, PriorStage::First, {o.lr_rotation, o.lr_root, o.lr_bone, o.shared_scale});
  if (o.progress) run.progress = [&](int done) { o.progress(done, total); };
  if (!stage2) run.decay_fraction = o.lr_decay, run.final_scale = o.lr_final;
  priors.begin_stage(v, PriorStage::First);
  r.energy_initial = energy(stage2 ? PriorStage::Second : PriorStage::First, nullptr);
  r.stages.push_back(run_stage(run, v, adam, priors, energy));
  const auto t2 = std::chrono::steady_clock::now();
  if (stage2) {
    run.name = "denoise stage II", run.iterations = o.stage2_iterations, run.stage = PriorStage::Second;
    run.decay_fraction = o.lr_decay, run.final_scale = o.lr_final;
    if (o.progress) run.progress = [&](int done) { o.progress(o.stage1_iterations + done, total); };
    if (o.refine_every > 0)
      run.after_step = [&](int it) {
        if ((it + 1) % o.refine_every == 0 && it + 1 < o.stage2_iterations) integrator_refine(fields, v);
      };
    priors.begin_stage(v, PriorStage::Second);
    r.stages.push_back(run_stage(run, v, adam, priors, energy));
  }
  priors.finish(v, r.stages);
  const auto t3 = std::chrono::steady_clock::now();
  r.energy_final = energy(stage2 ? PriorStage::Second : PriorStage::First, nullptr);
  r.motion = to_motion(v, model.fps);
  r.joints = r.motion.joint_positions();
  r.seconds_init = std::chrono::duration<double>(t1 - t0).count();
  r.seconds_stage1 = std::chrono::duration<double>(t2 - t1).count();
  r.seconds_stage2 = std::chrono::duration<double>(t3 - t2).count();
  return r;
}

}  // namespace nrmf::tto
