// Random starting states on the plausible set, then a projected rollout.
#include "host/tto/generate.hpp"

#include <random>

#include "host/tto/denoise.hpp"
#include "kernels/error.hpp"
#include "kernels/parallel/thread_budget.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/projection/rmf_grad.hpp"
#include "kernels/priors/rotation_prior.hpp"

namespace nrmf::tto {

using Eigen::Vector3d;

Sampler parse_sampler(const std::string& name) {
  if (name == "integrator") return Sampler::Integrator;
  if (name == "langevin") return Sampler::Langevin;
  if (name == "score") return Sampler::Score;
  throw Error("--sampler must be integrator, langevin or score, not '" + name + "'");
}

namespace {

// The start pose's positions in every frame, noised at the first level, sampled (the trajectory
// field's Langevin or the window denoiser's ladder), then the skeleton fitted to the sample; a
// given start state clamps the first frame.
Motion langevin_motion(const Model& model, const FieldSet& fields, int frames, const std::vector<Quatd>& theta, uint64_t seed,
                       const GenerateOptions& o, bool clamp_first) {
  constexpr int J = kCanonicalJoints;
  Motion start;
  start.skeleton = model.skeleton;
  start.fps = model.fps;
  start.frames = 1;
  start.root = {o.start_root};
  start.local.assign(J, Quatd::identity());
  start.local[0] = o.start_root_rotation;
  for (int j = 1; j < J; ++j) start.local[size_t(j)] = theta[size_t(j) - 1];
  const std::vector<Vector3d> pose = start.joint_positions();
  std::vector<Vector3d> p(size_t(frames) * J);
  std::vector<double> clamp(clamp_first ? p.size() : 0, 0.0);
  const double sigma = o.sampler == Sampler::Score ? o.score.sigma_start : o.langevin.sigma_start;
  std::mt19937_64 rng(seed ^ 0x6C616E67ull);
  std::normal_distribution<double> n(0, 1);
  for (int t = 0; t < frames; ++t)
    for (int j = 0; j < J; ++j) {
      const bool keep = clamp_first && t == 0;
      p[size_t(t) * J + j] = pose[size_t(j)] + (keep ? Vector3d::Zero() : Vector3d(sigma * Vector3d(n(rng), n(rng), n(rng))));
      if (keep) clamp[size_t(j)] = 1;
    }
  if (o.sampler == Sampler::Score) {
    if (model.window_denoiser.empty()) throw Error("--sampler score needs a model with a window denoiser (/window_denoiser)");
    clamp.resize(p.size(), 0.0);
    score_fill(model.window_denoiser, model.window_prior, p, frames, clamp, 0.0, o.score, rng());
    if (o.score_polish > 0) {
      ScoreFillOptions polish = o.score;
      polish.rule = ScoreFillOptions::Rule::Denoise, polish.renoise = 0;
      polish.levels = 4, polish.steps = o.score_polish_passes, polish.sigma_start = o.score_polish, polish.sigma_end = 0.01;
      score_fill(model.window_denoiser, model.window_prior, p, frames, clamp, 0.0, polish, 0);
    }
  } else {
    langevin_sample(model, fields, p, frames, clamp, o.langevin, rng());
  }
  DenoiseOptions fit;
  fit.w_smooth = o.langevin_fit_smooth;
  // The generation tables were measured with the fit before the score prior existed; with it the
  // fit is not measured yet.
  fit.priors.weights.score = 0;
  // The sample is the prior's own, at the training subjects' size already.
  fit.normalise_body_scale = false;
  Motion m = denoise(model, fields, p, frames, fit).motion;
  if (o.ground) ground_on_floor(m, o.ground_options);
  return m;
}

}  // namespace

Motion generate_motion(const Model& model, const FieldSet& fields, int frames, uint64_t seed, const GenerateOptions& o) {
  if (frames < 2) throw Error("generate needs at least 2 frames");
  constexpr int J = kModelledJoints;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  auto dir = [&] { return Vector3d(Vector3d(n(rng), n(rng), n(rng)).normalized()); };
  const bool given = !o.start_theta.empty() || !o.start_omega.empty();
  if (given && (o.start_theta.size() != size_t(J) || o.start_omega.size() != size_t(J)))
    throw Error("generate: a start state needs 21 rotations and 21 velocities");
  std::vector<Quatd> theta = o.start_theta;
  std::vector<Vector3d> omega = o.start_omega;
  if (!given) {
    theta.resize(J), omega.resize(J);
    if (o.start_from_prior && !model.rotation_prior.empty()) {
      Eigen::VectorXd z(3 * J);
      for (int k = 0; k < 3 * J; ++k) z[k] = o.start_prior_scale * n(rng);
      std::vector<Quatd> q(size_t(J) + 1, Quatd::identity());
      sample_rotation_prior(model.rotation_prior, z, q.data());
      for (int j = 0; j < J; ++j) theta[j] = so3::canonical_hemisphere(q[size_t(j) + 1]);
    } else {
      for (int j = 0; j < J; ++j) theta[j] = so3::canonical_hemisphere(so3::exp_quat(Vector3d(dir() * o.start_angle)));
      // Around a standing pose with the arms down (the rest is a T-pose): the shoulders turned
      // 70 degrees about the forward axis.
      theta[16 - 1] = so3::canonical_hemisphere(so3::exp_quat(Vector3d(0, 0, -1.2)) * theta[16 - 1]);
      theta[17 - 1] = so3::canonical_hemisphere(so3::exp_quat(Vector3d(0, 0, 1.2)) * theta[17 - 1]);
    }
    for (int j = 0; j < J; ++j) omega[j] = dir() * o.start_speed;
    ProjectionOptions start;
    start.max_iterations = 60;
    project_poses(fields[FieldKind::Pose], theta.data(), 1, start);
    project_motion(fields[FieldKind::Velocity], FieldKind::Velocity, theta.data(), nullptr, omega.data(), 1, fields.fps, start);
  }
  if (o.sampler != Sampler::Integrator) return langevin_motion(model, fields, frames, theta, seed, o, given);
  IntegratorOptions io = o.integrator;
  io.project = o.project;
  if (o.max_tilt > 0) keep_upright(model.skeleton, o.start_root_rotation, theta.data(), o.max_tilt);
  io.after_step = [&](int, Quatd* next, Vector3d*) {
    if (o.max_tilt > 0) keep_upright(model.skeleton, o.start_root_rotation, next, o.max_tilt);
    if (o.min_leg > 0) keep_standing(model.skeleton, o.start_root_rotation, next, o.min_leg, o.stand_rate);
  };
  const Rollout r = integrate(fields, theta.data(), omega.data(), nullptr, frames - 1, io);
  Motion m;
  m.skeleton = model.skeleton;
  m.fps = model.fps;
  m.frames = frames;
  m.root.assign(frames, o.start_root);
  m.local.resize(size_t(frames) * (J + 1));
  for (int t = 0; t < frames; ++t) {
    m.rotation(t, 0) = o.start_root_rotation;
    for (int j = 0; j < J; ++j) m.rotation(t, j + 1) = so3::canonical_hemisphere(r.theta[size_t(t) * J + j].normalized());
  }
  if (o.ground) ground_on_floor(m, o.ground_options);
  return m;
}

std::vector<Motion> generate_motions(const Model& model, const FieldSet& fields, int frames, int count, uint64_t seed, const Motion* from,
                                     const std::function<void(int done)>& progress, Sampler sampler) {
  GenerateOptions opt;
  opt.sampler = sampler;
  std::vector<Motion> motions(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    parallel::adapt_threads();
    if (from) start_from_frame(*from, int(long(k) * (from->frames - 2) / count), opt);
    motions[size_t(k)] = generate_motion(model, fields, frames, seed * 1000003 + uint64_t(k), opt);
    if (progress) progress(k + 1);
  }
  return motions;
}

void start_from_frame(const Motion& m, int t, GenerateOptions& o) {
  constexpr int J = kModelledJoints;
  if (m.joints() != J + 1) throw Error("generate: the start motion is not on the canonical 22-joint skeleton");
  if (t < 0 || t + 1 >= m.frames) throw Error("generate: the start frame needs a next frame for its velocity");
  o.start_theta.resize(J), o.start_omega.resize(J);
  for (int j = 0; j < J; ++j) {
    o.start_theta[size_t(j)] = m.rotation(t, j + 1);
    o.start_omega[size_t(j)] = so3::minus(m.rotation(t + 1, j + 1), m.rotation(t, j + 1)) * m.fps;
  }
  o.start_root_rotation = m.rotation(t, 0);
  o.start_root = m.root[size_t(t)];
}

}  // namespace nrmf::tto
