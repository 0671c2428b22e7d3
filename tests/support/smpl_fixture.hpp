// A synthetic SMPL-family model in the real files' keys and shapes (no body model can be shipped):
// vertices scattered round the canonical rest joints, each skinned to its joint and the parent,
// random shape and pose blend shapes, a regressor averaging each joint's own vertices.
#pragma once

#include <random>
#include <string>

#include "host/io/npy.hpp"
#include "host/io/npz.hpp"
#include "kernels/skeleton/skeleton.hpp"

namespace nrmf::test {

// joints: 24 (SMPL: the canonical 22 and two hands under the wrists) or more (the extra ones
// under the head); per_joint vertices each.
inline npz::Members synthetic_smpl_members(int joints = 24, int per_joint = 12, int shape_dims = 10, uint64_t seed = 7,
                                           bool int_faces = true) {
  const Skeleton& c = canonical_body();
  std::vector<int> parents(size_t(joints), -1);
  std::vector<Eigen::Vector3d> rest(static_cast<size_t>(joints));
  for (int j = 0; j < joints; ++j) {
    parents[size_t(j)] = j == 0 ? -1 : j < 22 ? c.parents[size_t(j)] : j == 22 ? 20 : j == 23 ? 21 : 15;
    const Eigen::Vector3d off = j < 22 ? c.offsets[size_t(j)] : Eigen::Vector3d(j == 22 ? 0.08 : j == 23 ? -0.08 : 0.02, 0, 0.03);
    rest[size_t(j)] = (j ? rest[size_t(parents[size_t(j)])] : Eigen::Vector3d(0, 0.9, 0)) + off;
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  const long V = long(joints) * per_joint, P = 9L * (joints - 1);
  npy::Array vt{{V, 3}, {}}, sd{{V, 3, shape_dims}, {}}, pd{{V, 3, P}, {}}, jr{{joints, V}, std::vector<double>(size_t(joints * V), 0.0)};
  npy::Array w{{V, joints}, std::vector<double>(size_t(V * joints), 0.0)}, kt{{2, joints}, {}}, f{{V - 2, 3}, {}};
  for (long v = 0; v < V; ++v) {
    const int j = int(v / per_joint);
    const Eigen::Vector3d x = rest[size_t(j)] + 0.04 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    vt.data.insert(vt.data.end(), {x.x(), x.y(), x.z()});
    for (int k = 0; k < 3 * shape_dims; ++k) sd.data.push_back(0.01 * n(rng));
    for (long k = 0; k < 3 * P; ++k) pd.data.push_back(0.002 * n(rng));
    jr.data[size_t(j * V + v)] = 1.0 / per_joint;
    const double a = j == 0 ? 1.0 : 0.5 + 0.5 * u(rng);
    w.data[size_t(v * joints + j)] = a;
    if (j > 0) w.data[size_t(v * joints + parents[size_t(j)])] = 1 - a;
  }
  for (int j = 0; j < joints; ++j) kt.data.push_back(j == 0 ? 4294967295.0 : parents[size_t(j)]);
  for (int j = 0; j < joints; ++j) kt.data.push_back(j);
  for (long v = 0; v + 2 < V; ++v) f.data.insert(f.data.end(), {double(v), double(v + 1), double(v + 2)});
  // Faces and the tree as the model sites store them: unsigned 32-bit and 64-bit integers.
  auto ints = [](const npy::Array& a, const char* descr, int width) {
    std::string h = std::string("{'descr': '") + descr + "', 'fortran_order': False, 'shape': " + npy::shape_string(a.shape) + ", }";
    h.resize(((h.size() + 11) / 64 + 1) * 64 - 11, ' ');
    h += '\n';
    std::string b = "\x93NUMPY\x01";
    b += '\0';
    b += char(h.size() & 0xff), b += char(h.size() >> 8);
    b += h;
    for (double x : a.data) {
      const uint64_t q = uint64_t(x);
      b.append(reinterpret_cast<const char*>(&q), size_t(width));
    }
    return b;
  };
  return {{"v_template", npy::format(vt, true)},
          {"shapedirs", npy::format(sd, true)},
          {"posedirs", npy::format(pd, true)},
          {"J_regressor", npy::format(jr, true)},
          {"weights", npy::format(w, true)},
          {"kintree_table", ints(kt, "<i8", 8)},
          {"f", int_faces ? ints(f, "<u4", 4) : npy::format(f, true)}};
}

}  // namespace nrmf::test
