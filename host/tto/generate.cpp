// Random starting states on the plausible set, then a projected rollout.
#include "host/tto/generate.hpp"

#include <random>

#include "kernels/error.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/projection/rmf_grad.hpp"

namespace nrmf::tto {

using Eigen::Vector3d;

Motion generate_motion(const Model& model, const FieldSet& fields, int frames, uint64_t seed, const GenerateOptions& o) {
  if (frames < 2) throw Error("generate needs at least 2 frames");
  constexpr int J = kModelledJoints;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  auto dir = [&] { return Vector3d(Vector3d(n(rng), n(rng), n(rng)).normalized()); };
  std::vector<Quatd> theta(J);
  std::vector<Vector3d> omega(J);
  for (int j = 0; j < J; ++j) theta[j] = so3::canonical_hemisphere(so3::exp_quat(Vector3d(dir() * o.start_angle)));
  for (int j = 0; j < J; ++j) omega[j] = dir() * o.start_speed;
  ProjectionOptions start;
  start.max_iterations = 60;
  project_poses(fields[FieldKind::Pose], theta.data(), 1, start);
  project_motion(fields[FieldKind::Velocity], FieldKind::Velocity, theta.data(), nullptr, omega.data(), 1, fields.fps, start);
  IntegratorOptions io = o.integrator;
  io.project = o.project;
  const Rollout r = integrate(fields, theta.data(), omega.data(), nullptr, frames - 1, io);
  Motion m;
  m.skeleton = model.skeleton;
  m.fps = model.fps;
  m.frames = frames;
  m.root.assign(frames, Vector3d(0, 0.95, 0));
  m.local.resize(size_t(frames) * (J + 1));
  for (int t = 0; t < frames; ++t) {
    m.rotation(t, 0) = Quatd::identity();
    for (int j = 0; j < J; ++j) m.rotation(t, j + 1) = so3::canonical_hemisphere(r.theta[size_t(t) * J + j].normalized());
  }
  return m;
}

}  // namespace nrmf::tto
