// Monocular fitting by test-time optimisation.
#include "host/tto/fit2d.hpp"

#include <chrono>
#include <algorithm>
#include <cmath>

#include "host/tto/initialise.hpp"
#include "kernels/error.hpp"

namespace nrmf::tto {

PriorOptions fit2d_prior_defaults() {
  PriorOptions p;
  p.weights.velocity = 0.2, p.weights.rotation = 1e-4, p.weights.window = 5e-5;
  p.window_reframe = 50;
  // On the disjoint tuning part w 1 and 10 took the fit from 26.53 to 34.24 and 33.16 mm, Acc Err 3.78 to 29.
  p.weights.trajectory = 0;
  // The window denoiser's pull, its noise level annealed from 5 to 1 cm: on the disjoint tuning
  // part (12 windows) w 1 took the fit from 25.97 to 23.39 mm and Acc Err 3.64 to 2.95 (w 0.3 /
  // 3: 24.07 / 24.65 mm; from 2 cm: 24.14 at w 1; from 10 cm: 24.52), results/fit2d/disjoint_tune/sweep_w_score*.md.
  p.weights.score = 1;
  p.score_sigma_start = 0.05, p.score_sigma_end = 0.01;
  return p;
}

TaskResult fit2d(const Model& model, const FieldSet& fields, const Camera& cam, const std::vector<double>& kp,
                 const std::vector<Eigen::Vector3d>& init, int T, const Fit2dOptions& o) {
  if (T < 3) throw Error("fit2d needs at least 3 frames");
  if (!o.frame_cameras.empty() && int(o.frame_cameras.size()) != T)
    throw Error("fit2d: " + std::to_string(o.frame_cameras.size()) + " cameras for " + std::to_string(T) + " frames");
  const std::vector<Camera>* per_frame = o.frame_cameras.empty() ? nullptr : &o.frame_cameras;
  const auto t0 = std::chrono::steady_clock::now();
  const bool free_bones = o.fit_bones && o.bones.empty();
  Variables v =
      initialise_from_joints(model.skeleton, init, T,
                             {o.init_sigma, o.ik_iterations, {}, o.bones, {}, {}, o.fit_rest && free_bones, o.debias_bones && free_bones});
  TaskResult r;
  PriorSet priors = start_priors(PriorTask(model, fields, o.scene.scene != nullptr), o.priors, v, r.stages);
  const auto t1 = std::chrono::steady_clock::now();
  Adam adam(v);
  const SceneTerms scene(o.scene, o.scene.scene ? to_motion(v, model.fps).joint_positions() : std::vector<Eigen::Vector3d>{}, T, model.fps);
  auto energy = [&](PriorStage s, Gradient* gr) {
    // The squared-pixel and squared-metre terms carry their own weights.
    PositionTerms positions(v, gr != nullptr);
    double e = positions.reprojection(cam, kp, o.w_reprojection, per_frame);
    e += positions.joints(init, o.init_mask, o.w_init);
    if (o.w_smooth > 0) e += positions.smoothness(o.w_smooth);
    e += priors.positions(positions, s);
    e += scene.add(positions);
    positions.add_gradient(gr);
    return e + priors.rotations(v, gr, s);
  };
  StageRun run("fit2d", o.iterations, PriorStage::Second, {o.lr_rotation, o.lr_root, o.lr_bone, 0.0});
  run.freeze_bones = !free_bones;
  if (o.progress) run.progress = [&](int done) { o.progress(done, o.iterations); };
  priors.begin_stage(v, PriorStage::Second);
  r.energy_initial = energy(PriorStage::Second, nullptr);
  r.stages.push_back(run_stage(run, v, adam, priors, energy));
  priors.finish(v, r.stages);
  const auto t2 = std::chrono::steady_clock::now();
  r.energy_final = energy(PriorStage::Second, nullptr);
  r.motion = to_motion(v, model.fps);
  r.joints = r.motion.joint_positions();
  r.seconds_init = std::chrono::duration<double>(t1 - t0).count();
  r.seconds_stage1 = std::chrono::duration<double>(t2 - t1).count();
  return r;
}

namespace {

using Eigen::Vector3d;

// Orthonormal frame (columns up, side, up x side) from an up direction and a rough side direction.
Eigen::Matrix3d frame_of(const Vector3d& up, const Vector3d& side) {
  const Vector3d u = up.normalized();
  Vector3d s = side - side.dot(u) * u;
  if (s.norm() < 1e-9) s = u.unitOrthogonal();
  s.normalize();
  Eigen::Matrix3d F;
  F << u, s, u.cross(s);
  return F;
}

}  // namespace

Skeleton body_with_height(const Skeleton& body, double height) {
  std::vector<double> l = body.bone_lengths();
  const double scale = height / body.rest_height();
  for (double& x : l) x *= scale;
  return body.with_bone_lengths(l);
}

std::vector<double> pelvis_only_mask(int T) {
  std::vector<double> m(size_t(T) * kCanonicalJoints, 0.0);
  for (int t = 0; t < T; ++t) m[size_t(t) * kCanonicalJoints] = 1.0;
  return m;
}

std::vector<Vector3d> joints_from_keypoints(const Skeleton& body, const Camera& fixed, const std::vector<double>& kp, int T,
                                            const std::vector<Camera>* per_frame) {
  auto cam_at = [&](int t) -> const Camera& { return per_frame ? (*per_frame)[size_t(t)] : fixed; };
  const int J = body.size();
  std::vector<Vector3d> rest(J);
  const std::vector<Quatd> identity(J, Quatd::identity());
  const Vector3d origin = Vector3d::Zero();
  forward_kinematics(body, 1, &origin, identity.data(), rest.data());
  auto seen = [&](int t, int j) { return kp[(size_t(t) * J + j) * 3 + 2] > 0; };
  // Focal-normalised image point of joint j: the direction of its viewing ray at unit depth.
  auto ray = [&](int t, int j) {
    const double* k = &kp[(size_t(t) * J + j) * 3];
    const Camera& cam = cam_at(t);
    return Vector3d((k[0] - cam.cx) / cam.fx, (k[1] - cam.cy) / cam.fy, 1.0);
  };
  // Segments whose rest length sets the scale: the upper and lower legs and the upper arms. Each is
  // one bone, so its length does not depend on the rest directions and its image length is at
  // most that length over the depth. The torso and the hip and shoulder widths span several bones
  // whose directions differ between skeletons: with a body's own bone lengths (fit2d --bones or
  // --height) on the model's directions they came out shorter than the person's, and the depth
  // too near (validation windows, keypoints alone: 1304 mm MPJPE against 397 without the scale).
  const int segments[][2] = {{1, 4}, {2, 5}, {4, 7}, {5, 8}, {16, 18}, {17, 19}};
  std::vector<double> depth(T, std::nan(""));
  for (int t = 0; t < T; ++t) {
    double best = 0;
    for (const auto& sg : segments)
      if (seen(t, sg[0]) && seen(t, sg[1]))
        best = std::max(best, (ray(t, sg[0]) - ray(t, sg[1])).norm() / (rest[sg[0]] - rest[sg[1]]).norm());
    if (best > 0) depth[t] = 1.0 / best;
  }
  std::vector<double> z(T, 3.0);  // nothing seen anywhere: 3 m in front of the camera
  for (int t = 0; t < T; ++t) {
    std::vector<double> near;
    for (int u = std::max(0, t - 7); u <= std::min(T - 1, t + 7); ++u)
      if (std::isfinite(depth[u])) near.push_back(depth[u]);
    if (near.empty()) continue;
    std::nth_element(near.begin(), near.begin() + long(near.size() / 2), near.end());
    z[t] = near[near.size() / 2];
  }
  const Eigen::Matrix3d rest_frame = frame_of(rest[12] - rest[0], rest[2] - rest[1]);
  std::vector<Vector3d> out(size_t(T) * J);
  Vector3d pelvis_c(0, 0, 3.0);
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();
  for (int t = 0; t < T; ++t) {
    const Camera& cam = cam_at(t);
    // The pelvis's viewing ray, or the hips' midpoint's when the pelvis is not seen.
    const bool hips = seen(t, 1) && seen(t, 2), pelvis = seen(t, 0) || hips;
    const Vector3d pelvis_ray = seen(t, 0) ? ray(t, 0) : Vector3d(0.5 * (ray(t, 1) + ray(t, 2)));
    // Image directions at the body's depth, in camera coordinates, then in the world.
    if (pelvis && seen(t, 12)) {
      const Vector3d up_c = z[t] * (ray(t, 12) - pelvis_ray);
      const Vector3d side_c = hips ? Vector3d(z[t] * (ray(t, 2) - ray(t, 1))) : Vector3d(cam.R * turn * rest_frame.col(1));
      turn = frame_of(cam.R.transpose() * up_c, cam.R.transpose() * side_c) * rest_frame.transpose();
    }
    // Place the pelvis so the seen joints' rays, at the body's depth, match the turned rest body
    // on average (exact for the pelvis itself when it alone is seen).
    Vector3d sum = Vector3d::Zero();
    int n = 0;
    for (int j = 0; j < J; ++j)
      if (seen(t, j)) sum += z[t] * ray(t, j) - cam.R * turn * (rest[j] - rest[0]), ++n;
    if (n > 0) pelvis_c = sum / n;
    const Vector3d pelvis_w = cam.R.transpose() * (pelvis_c - cam.t);
    for (int j = 0; j < J; ++j) out[size_t(t) * J + j] = pelvis_w + turn * (rest[j] - rest[0]);
  }
  return out;
}

std::vector<double> checked_keypoints(const npy::Array& raw, const std::string& source, KeypointFormat format) {
  const npy::Array kp = canonical_keypoints(raw, format, source);
  npy::require_shape(kp, {-1, kCanonicalJoints, 3}, source);
  npy::Array clean = kp;
  for (size_t i = 0; i + 2 < clean.data.size(); i += 3)
    if (clean.data[i + 2] == 0) clean.data[i] = clean.data[i + 1] = 0;
  npy::require_finite(clean, source);
  for (size_t i = 2; i < clean.data.size(); i += 3)
    if (clean.data[i] < 0) throw Error(source + ": confidence at " + npy::index_string(kp.shape, i) + " is negative");
  if (kp.shape[0] < 3) throw Error(source + ": fitting needs at least 3 frames, found " + std::to_string(kp.shape[0]));
  return std::move(clean.data);
}

std::vector<Eigen::Vector3d> fit2d_start(const Skeleton& model_body, double height, const Skeleton* other, const std::string& other_source,
                                         const Camera& cam, const std::vector<double>& kp, int frames, std::vector<Eigen::Vector3d> init,
                                         Fit2dOptions& opt) {
  Skeleton body = model_body;
  if (height > 0) {
    body = body_with_height(body, height);
  } else if (other) {
    if (!other->same_topology(body)) throw Error(other_source + ": not a canonical 22-joint body");
    body = body.with_bone_lengths(other->bone_lengths());
  }
  if (height > 0 || other) opt.bones = body.bone_lengths();
  if (!init.empty()) return init;
  opt.init_mask = pelvis_only_mask(frames);
  opt.fit_bones = false;
  // The window prior is off: its gradients, which set Adam's scale, stalled a fit that must move
  // the whole body in depth (results/fit2d/tuning.md).
  opt.priors.weights.window = 0;
  return joints_from_keypoints(body, cam, kp, frames, opt.frame_cameras.empty() ? nullptr : &opt.frame_cameras);
}

}  // namespace nrmf::tto
