// SMPL-family model files and linear blend skinning (smpl_model.hpp; smplx's lbs() step by step:
// v_shaped, J, pose feature (R - I) of joints 1.., v_posed, the chain's transforms, weights).
#include "host/import/smpl_model.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>

#include "host/io/npy.hpp"
#include "host/io/npz.hpp"
#include "kernels/error.hpp"
#include "kernels/skeleton/skeleton.hpp"
#include "kernels/so3/so3.hpp"

namespace nrmf {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

npy::Array member(const npz::Members& f, const std::string& key, const std::string& path, bool required = true) {
  if (!required && !f.count(key)) return {};
  return npz::numeric_member(f, key, path, "not an SMPL-family model: it has no '" + key + "' array");
}

std::string kind_of(long joints) {
  if (joints == 24) return "SMPL";
  if (joints == 52) return "SMPL+H";
  if (joints == 55) return "SMPL-X";
  return "SMPL-family (" + std::to_string(joints) + " joints)";
}

}  // namespace

bool is_smpl_model_path(const std::string& path) { return path.size() > 4 && path.compare(path.size() - 4, 4, ".npz") == 0; }

SmplModel read_smpl_model(const std::string& path) {
  const npz::Members f = npz::read(path);
  SmplModel m;
  const npy::Array vt = member(f, "v_template", path);
  npy::require_shape(vt, {-1, 3}, path + ":v_template");
  m.vertices = vt.shape[0];
  if (m.vertices < 1) throw Error(path + ": v_template has no vertices");
  const npy::Array jr = member(f, "J_regressor", path);
  npy::require_shape(jr, {-1, m.vertices}, path + ":J_regressor");
  m.joints = jr.shape[0];
  if (m.joints < kCanonicalJoints) throw Error(path + ": J_regressor has " + std::to_string(m.joints) + " joints, fewer than 22");
  const npy::Array sd = member(f, "shapedirs", path), pd = member(f, "posedirs", path), w = member(f, "weights", path);
  const npy::Array kt = member(f, "kintree_table", path), faces = member(f, "f", path, false);
  npy::require_shape(sd, {m.vertices, 3, -1}, path + ":shapedirs");
  npy::require_shape(pd, {m.vertices, 3, 9 * (m.joints - 1)}, path + ":posedirs");
  npy::require_shape(w, {m.vertices, m.joints}, path + ":weights");
  npy::require_shape(kt, {2, m.joints}, path + ":kintree_table");
  m.kind = kind_of(m.joints);
  m.shape_dims = sd.shape[2];
  m.pose_basis = pd.shape[2];
  m.v_template = vt.data, m.shapedirs = sd.data, m.posedirs = pd.data, m.j_regressor = jr.data, m.weights = w.data;
  const Skeleton& canon = canonical_body();
  m.parents.assign(size_t(m.joints), -1);
  for (long j = 1; j < m.joints; ++j) {
    const double p = kt.data[size_t(j)];
    if (!(p >= 0 && p < double(j)))
      throw Error(path + ": kintree_table gives joint " + std::to_string(j) + " the parent " + std::to_string(long(p)) +
                  " (parents must come first)");
    m.parents[size_t(j)] = int(p);
    if (j < kCanonicalJoints && m.parents[size_t(j)] != canon.parents[size_t(j)])
      throw Error(path + ": joint " + std::to_string(j) + "'s parent is " + std::to_string(m.parents[size_t(j)]) + ", not SMPL's " +
                  std::to_string(canon.parents[size_t(j)]) + " (the first 22 joints must be in SMPL order)");
  }
  if (!faces.data.empty()) {
    npy::require_shape(faces, {-1, 3}, path + ":f");
    m.faces.reserve(faces.data.size());
    for (double v : faces.data) {
      if (!(v >= 0 && v < double(m.vertices)) || v != std::floor(v))
        throw Error(path + ": a face names vertex " + std::to_string(v) + ", outside 0.." + std::to_string(m.vertices - 1));
      m.faces.push_back(int(v));
    }
  }
  return m;
}

std::shared_ptr<const SmplModel> cached_smpl_model(const std::string& path) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const SmplModel>> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  auto& slot = cache[path];
  if (!slot) slot = std::make_shared<const SmplModel>(read_smpl_model(path));
  return slot;
}

SmplShape shape_smpl(const SmplModel& m, const std::vector<double>& betas) {
  for (double b : betas)
    if (!std::isfinite(b)) throw Error("body shape: betas must be finite");
  const long K = std::min<long>(m.shape_dims, long(betas.size()));
  SmplShape s;
  s.vertices.resize(size_t(m.vertices));
  for (long v = 0; v < m.vertices; ++v)
    for (int c = 0; c < 3; ++c) {
      double x = m.v_template[size_t(3 * v + c)];
      const double* dirs = &m.shapedirs[size_t((3 * v + c) * m.shape_dims)];
      for (long k = 0; k < K; ++k) x += dirs[k] * betas[size_t(k)];
      s.vertices[size_t(v)][c] = x;
    }
  s.joints.assign(size_t(m.joints), Vector3d::Zero());
  for (long j = 0; j < m.joints; ++j)
    for (long v = 0; v < m.vertices; ++v) {
      const double w = m.j_regressor[size_t(j * m.vertices + v)];
      if (w != 0) s.joints[size_t(j)] += w * s.vertices[size_t(v)];
    }
  return s;
}

Skeleton smpl_skeleton(const SmplShape& shape) {
  Skeleton s = canonical_body();
  for (int j = 1; j < kCanonicalJoints; ++j) s.offsets[size_t(j)] = shape.joints[size_t(j)] - shape.joints[size_t(s.parents[j])];
  s.offsets[0] = Vector3d::Zero();
  return s;
}

std::vector<Vector3d> skin_smpl(const SmplModel& m, const SmplShape& shape, const Quatd* local, int n, const Vector3d& pelvis,
                                std::vector<Vector3d>* posed_joints) {
  if (n < 1 || n > m.joints)
    throw Error("skinning: " + std::to_string(n) + " rotations for a body of " + std::to_string(m.joints) + " joints");
  const size_t NJ = size_t(m.joints);
  std::vector<Matrix3d> R(NJ, Matrix3d::Identity());
  for (int j = 0; j < n; ++j) R[size_t(j)] = so3::matrix_from_quat(local[j].normalized());
  // Pose feature: (R_j - I) row-major for j >= 1; joints left at identity contribute nothing.
  std::vector<std::pair<long, double>> feature;
  for (size_t j = 1; j < NJ; ++j)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        const double x = R[j](r, c) - (r == c ? 1.0 : 0.0);
        if (x != 0) feature.emplace_back(long((j - 1) * 9 + size_t(r) * 3 + size_t(c)), x);
      }
  // The chain: G_j = G_parent [R_j | J_j - J_parent]; skinning uses A_j = [G_j.R | G_j.t - G_j.R J_j].
  std::vector<Matrix3d> GR(NJ);
  std::vector<Vector3d> Gt(NJ), At(NJ);
  for (size_t j = 0; j < NJ; ++j) {
    const int p = m.parents[j];
    if (p < 0) {
      GR[j] = R[j], Gt[j] = shape.joints[j];
    } else {
      GR[j] = GR[size_t(p)] * R[j];
      Gt[j] = GR[size_t(p)] * (shape.joints[j] - shape.joints[size_t(p)]) + Gt[size_t(p)];
    }
    At[j] = Gt[j] - GR[j] * shape.joints[j];
  }
  const Vector3d shift = pelvis - Gt[0];
  std::vector<Vector3d> out(size_t(m.vertices));
  for (long v = 0; v < m.vertices; ++v) {
    Vector3d x = shape.vertices[size_t(v)];
    for (int c = 0; c < 3; ++c) {
      const double* dirs = &m.posedirs[size_t((3 * v + c) * m.pose_basis)];
      for (const auto& [k, f] : feature) x[c] += dirs[k] * f;
    }
    Matrix3d TR = Matrix3d::Zero();
    Vector3d Tt = Vector3d::Zero();
    const double* w = &m.weights[size_t(v) * NJ];
    for (size_t j = 0; j < NJ; ++j)
      if (w[j] != 0) TR += w[j] * GR[j], Tt += w[j] * At[j];
    out[size_t(v)] = TR * x + Tt + shift;
  }
  if (posed_joints) {
    posed_joints->resize(NJ);
    for (size_t j = 0; j < NJ; ++j) (*posed_joints)[j] = Gt[j] + shift;
  }
  return out;
}

std::vector<Vector3d> motion_vertices(const SmplModel& model, const SmplShape& shape, const Motion& m) {
  if (m.joints() != kCanonicalJoints) throw Error("body mesh: the motion must be on the canonical 22-joint body");
  const std::vector<Vector3d> P = m.joint_positions();
  std::vector<Vector3d> out;
  out.reserve(size_t(m.frames) * size_t(model.vertices));
  for (int t = 0; t < m.frames; ++t) {
    const std::vector<Vector3d> v =
        skin_smpl(model, shape, &m.local[size_t(t) * kCanonicalJoints], kCanonicalJoints, P[size_t(t) * kCanonicalJoints]);
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

std::string obj_bytes(const std::vector<Vector3d>& vertices, const std::vector<int>& faces, const std::string& comment, int frames) {
  if (frames < 1 || vertices.size() % size_t(frames) != 0)
    throw Error("obj: " + std::to_string(vertices.size()) + " vertices in " + std::to_string(frames) + " frames");
  const size_t V = vertices.size() / size_t(frames);
  std::string s = "# " + comment + "\n";
  char line[128];
  for (int f = 0; f < frames; ++f) {
    if (frames > 1) {
      std::snprintf(line, sizeof line, "o frame_%05d\n", f);
      s += line;
    }
    for (size_t v = 0; v < V; ++v) {
      const Vector3d& x = vertices[size_t(f) * V + v];
      std::snprintf(line, sizeof line, "v %.6f %.6f %.6f\n", x.x(), x.y(), x.z());
      s += line;
    }
    const long base = long(f) * long(V) + 1;
    for (size_t i = 0; i + 2 < faces.size(); i += 3) {
      std::snprintf(line, sizeof line, "f %ld %ld %ld\n", faces[i] + base, faces[i + 1] + base, faces[i + 2] + base);
      s += line;
    }
  }
  return s;
}

}  // namespace nrmf
