// Monocular fitting by test-time optimisation.
#include "host/tto/fit2d.hpp"

#include <chrono>
#include <cmath>

#include "host/tto/adam.hpp"
#include "kernels/error.hpp"
#include "kernels/mlp/evaluator.hpp"

namespace nrmf::tto {

DenoiseResult fit2d(const Model& model, const Camera& cam, const std::vector<double>& kp, const std::vector<Eigen::Vector3d>& init, int T,
                    const Fit2dOptions& o) {
  if (T < 3) throw Error("fit2d needs at least 3 frames");
  const auto t0 = std::chrono::steady_clock::now();
  Variables v = initialise_from_joints(model.skeleton, init, T, o.init_sigma, 15);
  const auto t1 = std::chrono::steady_clock::now();
  auto pose = o.fields(model.field(FieldKind::Pose), FieldKind::Pose);
  auto vel = o.fields(model.field(FieldKind::Velocity), FieldKind::Velocity);
  auto acc = o.fields(model.field(FieldKind::Acceleration), FieldKind::Acceleration);
  Adam adam(v);
  const AdamRates rates{0.005, 0.004, 0.0005};
  Gradient g(v);
  const std::vector<double> no_mask;
  auto energy = [&](Gradient* gr) {
    // The squared-pixel and squared-metre terms carry their own weights.
    PositionTerms positions(v, gr != nullptr);
    double e = positions.reprojection(cam, kp, o.w_reprojection);
    e += positions.joints(init, no_mask, o.w_init);
    if (o.w_smooth > 0) e += positions.smoothness(o.w_smooth);
    positions.add_gradient(gr);
    if (o.use_priors) {
      e += pose_prior(*pose, v, o.w_pose, gr);
      e += velocity_prior(*vel, v, o.w_velocity, model.fps, gr);
      e += acceleration_prior(*acc, v, o.w_acceleration, model.fps, gr);
    }
    return e;
  };
  DenoiseResult r;
  r.energy_initial = energy(nullptr);
  r.stages.push_back({"fit2d"});
  for (int it = 0; it < o.iterations; ++it) {
    g.clear();
    r.stages.back().record(energy(&g));
    adam.step(v, g, rates);
    if (o.progress) o.progress(it + 1, o.iterations);
  }
  r.stages.back().finish();
  const auto t2 = std::chrono::steady_clock::now();
  r.energy_final = energy(nullptr);
  r.motion = to_motion(v, model.fps);
  r.joints = r.motion.joint_positions();
  r.seconds_init = std::chrono::duration<double>(t1 - t0).count();
  r.seconds_stage1 = std::chrono::duration<double>(t2 - t1).count();
  return r;
}

}  // namespace nrmf::tto
