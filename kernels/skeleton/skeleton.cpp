// Skeleton queries and the canonical SMPL-22 body (DESIGN §3).
#include "kernels/skeleton/skeleton.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "kernels/error.hpp"

namespace nrmf {

int Skeleton::index_of(const std::string& name) const {
  for (int j = 0; j < size(); ++j)
    if (names[j] == name) return j;
  return -1;
}

std::vector<std::vector<int>> Skeleton::children() const {
  std::vector<std::vector<int>> c(size());
  for (int j = 1; j < size(); ++j) c[parents[j]].push_back(j);
  return c;
}

bool Skeleton::is_ancestor(int ancestor, int joint) const {
  for (int p = parents[joint]; p >= 0; p = parents[p])
    if (p == ancestor) return true;
  return false;
}

std::vector<double> Skeleton::bone_lengths() const {
  std::vector<double> l(size());
  for (int j = 0; j < size(); ++j) l[j] = offsets[j].norm();
  return l;
}

double Skeleton::rest_height() const {
  std::vector<Eigen::Vector3d> p(size_t(size()), Eigen::Vector3d::Zero());
  double lo = 0, hi = 0;
  for (int j = 1; j < size(); ++j) {
    p[size_t(j)] = p[size_t(parents[j])] + offsets[j];
    lo = std::min(lo, p[size_t(j)].y());
    hi = std::max(hi, p[size_t(j)].y());
  }
  return hi - lo;
}

Skeleton Skeleton::with_bone_lengths(const std::vector<double>& lengths) const {
  if (int(lengths.size()) != size()) throw Error("bone lengths: expected " + std::to_string(size()) + " values");
  Skeleton s = *this;
  for (int j = 0; j < size(); ++j) {
    const double n = offsets[j].norm();
    // A zero-length bone has no direction to scale along; it stays at zero.
    s.offsets[j] = n > 0 ? Eigen::Vector3d(offsets[j] * (lengths[j] / n)) : Eigen::Vector3d::Zero();
  }
  return s;
}

bool Skeleton::same_topology(const Skeleton& other) const { return names == other.names && parents == other.parents; }

void Skeleton::validate() const {
  if (size() == 0) throw Error("skeleton has no joints");
  if (int(parents.size()) != size() || int(offsets.size()) != size()) throw Error("skeleton arrays differ in length");
  if (parents[0] != -1) throw Error("skeleton: joint 0 must be the root");
  std::set<std::string> seen;
  for (int j = 0; j < size(); ++j) {
    if (j > 0 && (parents[j] < 0 || parents[j] >= j)) throw Error("skeleton: parent of joint '" + names[j] + "' does not precede it");
    if (!seen.insert(names[j]).second) throw Error("skeleton: joint name '" + names[j] + "' repeats");
    if (!offsets[j].allFinite()) throw Error("skeleton: offset of joint '" + names[j] + "' is not finite");
  }
}

namespace {

Skeleton make_canonical() {
  Skeleton s;
  s.names = {"pelvis",        "left_hip",       "right_hip",  "spine1",      "left_knee",  "right_knee",  "spine2",       "left_ankle",
             "right_ankle",   "spine3",         "left_foot",  "right_foot",  "neck",       "left_collar", "right_collar", "head",
             "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist"};
  s.parents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19};
  // An adult of about 1.7 m in the T-pose; per-sequence imports replace these lengths.
  s.offsets = {{0, 0, 0},     {0.06, -0.09, 0},  {-0.06, -0.09, 0},  {0, 0.11, 0},    {0, -0.38, 0},    {0, -0.38, 0},
               {0, 0.135, 0}, {0, -0.40, 0},     {0, -0.40, 0},      {0, 0.055, 0},   {0, -0.05, 0.12}, {0, -0.05, 0.12},
               {0, 0.21, 0},  {0.075, 0.115, 0}, {-0.075, 0.115, 0}, {0, 0.09, 0.03}, {0.10, 0.03, 0},  {-0.10, 0.03, 0},
               {0.26, 0, 0},  {-0.26, 0, 0},     {0.25, 0, 0},       {-0.25, 0, 0}};
  s.validate();
  return s;
}

}  // namespace

const Skeleton& canonical_body() {
  static const Skeleton s = make_canonical();
  return s;
}

const std::vector<Eigen::Vector3d>& canonical_rest_directions() {
  static const std::vector<Eigen::Vector3d> d = [] {
    std::vector<Eigen::Vector3d> out;
    for (const auto& o : canonical_body().offsets) out.push_back(o.norm() > 0 ? Eigen::Vector3d(o.normalized()) : Eigen::Vector3d::Zero());
    return out;
  }();
  return d;
}

}  // namespace nrmf
