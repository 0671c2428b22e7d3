// AMASS .npz import (docs/formats.md): SMPL-family axis-angle poses of the first 22 joints (SMPL
// order = the canonical body), Z-up world turned to Y-up, pelvis at J_0 + trans, resampled to 30 fps.
#include "host/import/amass.hpp"

#include <cmath>
#include <map>
#include <mutex>

#include "host/import/import.hpp"
#include "host/import/resample.hpp"
#include "host/io/npy.hpp"
#include "kernels/error.hpp"
#include "kernels/so3/so3.hpp"

namespace nrmf {

namespace {

using Eigen::Vector3d;

// Integers are read too: HuMoR saves fps as one.
npy::Array member(const npz::Members& f, const std::string& key, const std::string& source) {
  return npz::numeric_member(f, key, source, "has no '" + key + "' array");
}

// AMASS world: Z up. Ours: Y up. C = Rx(-90°) maps (x, y, z) to (x, z, -y).
const Eigen::Matrix3d& z_up_to_y_up() {
  static const Eigen::Matrix3d C = (Eigen::Matrix3d() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished();
  return C;
}

}  // namespace

AmassBody amass_body_of(const Skeleton& s) {
  AmassBody b;
  b.rest.resize(size_t(s.size()));
  for (int j = 0; j < s.size(); ++j) b.rest[size_t(j)] = (j ? b.rest[size_t(s.parents[j])] : Vector3d::Zero()) + s.offsets[size_t(j)];
  return b;
}

std::shared_ptr<const AmassBody> cached_amass_body(const std::string& path) {
  static std::mutex m;
  static std::map<std::string, std::shared_ptr<const AmassBody>> cache;
  const std::lock_guard<std::mutex> lock(m);
  auto& slot = cache[path];
  if (!slot) slot = std::make_shared<const AmassBody>(read_amass_body(path));
  return slot;
}

std::vector<Vector3d> AmassBody::joints(const std::vector<double>& betas) const {
  if (!from_model) return rest;
  const long K = std::min<long>(shape_dims, long(betas.size()));
  std::vector<double> v(v_template);
  for (long i = 0; i < vertices * 3; ++i)
    for (long k = 0; k < K; ++k) v[size_t(i)] += shapedirs[size_t(i * shape_dims + k)] * betas[size_t(k)];
  std::vector<Vector3d> J(kCanonicalJoints, Vector3d::Zero());
  for (int j = 0; j < kCanonicalJoints; ++j)
    for (long n = 0; n < vertices; ++n) {
      const double w = j_regressor[size_t(j * vertices + n)];
      if (w != 0) J[size_t(j)] += w * Vector3d(v[size_t(3 * n)], v[size_t(3 * n + 1)], v[size_t(3 * n + 2)]);
    }
  return J;
}

AmassBody read_amass_body(const std::string& path) {
  AmassBody b;
  if (path.size() > 4 && path.compare(path.size() - 4, 4, ".npz") == 0) {
    const npz::Members f = npz::read(path);
    const npy::Array vt = member(f, "v_template", path), sd = member(f, "shapedirs", path), jr = member(f, "J_regressor", path);
    npy::require_shape(vt, {-1, 3}, path + ":v_template");
    b.vertices = vt.shape[0];
    npy::require_shape(sd, {b.vertices, 3, -1}, path + ":shapedirs");
    npy::require_shape(jr, {-1, b.vertices}, path + ":J_regressor");
    if (jr.shape[0] < kCanonicalJoints) throw Error(path + ": J_regressor has fewer than 22 joints");
    b.from_model = true;
    b.v_template = vt.data;
    b.shapedirs = sd.data;
    b.j_regressor = jr.data;
    b.shape_dims = sd.shape[2];
    b.regressor_rows = jr.shape[0];
    return b;
  }
  return amass_body_of(import_file(path).motion.skeleton);
}

std::string amass_npz_bytes(const Motion& m) { return npz::format(amass_members(m), true); }

npz::Members amass_members(const Motion& m, const std::string& gender, const std::vector<double>& betas) {
  if (m.joints() != kCanonicalJoints) throw Error("AMASS export needs a motion on the canonical 22-joint body");
  const Eigen::Matrix3d& C = z_up_to_y_up();
  const Quatd Cq_inv = so3::quat_from_matrix(Eigen::Matrix3d(C.transpose()));
  // SMPL places the pelvis at J_0 + trans; J_0 is the pelvis rest joint amass_body_of gives this
  // body, and the pelvis is where forward kinematics puts joint 0.
  const Vector3d J0 = m.skeleton.offsets[0];
  const std::vector<Vector3d> P = m.joint_positions();
  const long T = m.frames;
  npy::Array poses{{T, 3 * kCanonicalJoints}, {}}, root_orient{{T, 3}, {}}, pose_body{{T, 3 * kModelledJoints}, {}}, trans{{T, 3}, {}};
  for (int t = 0; t < m.frames; ++t) {
    for (int j = 0; j < kCanonicalJoints; ++j) {
      const Vector3d a = so3::log_quat(j == 0 ? Quatd(Cq_inv * m.rotation(t, 0)) : m.rotation(t, j));
      std::vector<double>& split = j == 0 ? root_orient.data : pose_body.data;
      poses.data.insert(poses.data.end(), {a.x(), a.y(), a.z()});
      split.insert(split.end(), {a.x(), a.y(), a.z()});
    }
    const Vector3d tr = C.transpose() * P[size_t(t) * kCanonicalJoints] - J0;
    trans.data.insert(trans.data.end(), {tr.x(), tr.y(), tr.z()});
  }
  npz::Members f = {{"poses", npy::format(poses, true)},
                    {"root_orient", npy::format(root_orient, true)},
                    {"pose_body", npy::format(pose_body, true)},
                    {"trans", npy::format(trans, true)},
                    {"mocap_frame_rate", npy::format(npy::Array{{}, {m.fps}}, true)},
                    {"mocap_framerate", npy::format(npy::Array{{}, {m.fps}}, true)},
                    {"gender", npy::format_text(gender)}};
  if (!betas.empty()) f["betas"] = npy::format(npy::Array{{long(betas.size())}, betas}, true);
  return f;
}

namespace {

// HuMoR's processed files (`*_poses_N_frames_30_fps.npz`) split the pose into root_orient and
// pose_body and name the rate `fps`; as one `poses` array and a rate key they read like the release.
bool humor_layout(const npz::Members& f) { return !f.count("poses") && f.count("root_orient") && f.count("pose_body"); }

npz::Members release_layout(const npz::Members& f, const std::string& source) {
  const npy::Array root = member(f, "root_orient", source), body = member(f, "pose_body", source);
  npy::require_shape(root, {-1, 3}, source + ":root_orient");
  npy::require_shape(body, {root.shape[0], 3 * kModelledJoints}, source + ":pose_body");
  npy::Array poses{{root.shape[0], 3 * kCanonicalJoints}, {}};
  for (long t = 0; t < root.shape[0]; ++t) {
    poses.data.insert(poses.data.end(), root.data.begin() + 3 * t, root.data.begin() + 3 * (t + 1));
    poses.data.insert(poses.data.end(), body.data.begin() + 3 * kModelledJoints * t, body.data.begin() + 3 * kModelledJoints * (t + 1));
  }
  npz::Members out = f;
  out["poses"] = npy::format(poses, true);
  if (!f.count("mocap_framerate") && !f.count("mocap_frame_rate") && f.count("fps")) out["mocap_framerate"] = f.at("fps");
  return out;
}

}  // namespace

Motion amass_motion(const npz::Members& given, const AmassBody& body, const std::string& source, AmassSource* info) {
  // Only HuMoR's files are rewritten; the release's members are not copied.
  const npz::Members converted = humor_layout(given) ? release_layout(given, source) : npz::Members{};
  const npz::Members& f = converted.empty() ? given : converted;
  const npy::Array poses = member(f, "poses", source), trans = member(f, "trans", source);
  if (poses.shape.size() != 2 || poses.shape[1] < 3 * kCanonicalJoints || poses.shape[1] % 3)
    throw Error(source + ": 'poses' must be (T, 3·joints) axis-angle with at least 22 joints, found " + npy::shape_string(poses.shape));
  const long T = poses.shape[0];
  if (T < 1) throw Error(source + ": 'poses' has no frames");
  npy::require_shape(trans, {T, 3}, source + ":trans");
  const char* key = f.count("mocap_framerate") ? "mocap_framerate" : f.count("mocap_frame_rate") ? "mocap_frame_rate" : nullptr;
  if (!key) throw Error(source + ": no frame rate ('mocap_framerate', 'mocap_frame_rate' or HuMoR's 'fps'); nrmf does not guess one");
  const npy::Array rate = member(f, key, source);
  if (rate.data.size() != 1 || !(rate.data[0] >= 1 && rate.data[0] <= 1000))
    throw Error(source + ": '" + key + "' must be one frame rate in 1..1000 fps");
  const double fps = rate.data[0];
  std::vector<double> betas;
  if (f.count("betas"))
    betas = member(f, "betas", source).data;
  else if (body.from_model)
    throw Error(source + ": has no 'betas' to shape the body model with");

  const std::vector<Vector3d> J = body.joints(betas);
  const Skeleton& canon = canonical_body();
  Skeleton skel = canon;
  for (int j = 1; j < kCanonicalJoints; ++j) skel.offsets[size_t(j)] = J[size_t(j)] - J[size_t(canon.parents[j])];
  skel.offsets[0] = Vector3d::Zero();
  skel.validate();

  const Eigen::Matrix3d& C = z_up_to_y_up();
  const Quatd Cq = so3::quat_from_matrix(C);
  const long D = poses.shape[1];
  std::vector<Vector3d> root(static_cast<size_t>(T));
  std::vector<Quatd> local(static_cast<size_t>(T) * kCanonicalJoints);
  std::vector<double> times(static_cast<size_t>(T));
  for (long t = 0; t < T; ++t) {
    times[size_t(t)] = double(t) / fps;
    for (int j = 0; j < kCanonicalJoints; ++j) {
      const double* a = &poses.data[size_t(t * D + 3 * j)];
      Quatd q = so3::exp_quat(Vector3d(a[0], a[1], a[2]));
      if (j == 0) q = Cq * q;
      local[size_t(t) * kCanonicalJoints + j] = so3::canonical_hemisphere(q);
    }
    // SMPL rotates about the pelvis rest joint J_0 and then adds trans.
    root[size_t(t)] = C * (J[0] + Vector3d(trans.data[size_t(3 * t)], trans.data[size_t(3 * t + 1)], trans.data[size_t(3 * t + 2)]));
  }
  Motion m;
  m.skeleton = skel;
  if (std::abs(fps - kInternalFps) < 1e-9) {
    m.frames = int(T);
    m.root = root;
    m.local = local;
  } else {
    const Resampled r = resample(times, root, local, kCanonicalJoints, kInternalFps);
    m.frames = int(r.times.size());
    m.root = r.root;
    m.local = r.local;
  }
  m.validate(source);
  if (info) *info = {fps, int(T)};
  return m;
}

Motion import_amass(const std::string& path, const AmassBody& body) { return amass_motion(npz::read(path), body, path); }

}  // namespace nrmf
