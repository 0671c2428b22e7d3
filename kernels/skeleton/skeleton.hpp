// A generic skeleton (names, parents, rest offsets) and the canonical SMPL-22 body of DESIGN §3.
// Offsets are in metres, each in its parent's frame; parents always precede their children.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace nrmf {

struct Skeleton {
  std::vector<std::string> names;
  std::vector<int> parents;              // parents[0] == -1, parents[j] < j
  std::vector<Eigen::Vector3d> offsets;  // rest offset of joint j from its parent

  int size() const { return int(names.size()); }
  int index_of(const std::string& name) const;  // -1 when absent
  std::vector<std::vector<int>> children() const;
  bool is_ancestor(int ancestor, int joint) const;  // strict ancestor
  std::vector<double> bone_lengths() const;
  // The rest pose's vertical span (max minus min Y over its joints): head joint to the lowest foot
  // joint for the canonical T-pose, which is what fit2d --height sets.
  double rest_height() const;
  // Same topology and rest directions, bones rescaled to the given lengths.
  Skeleton with_bone_lengths(const std::vector<double>& lengths) const;
  bool same_topology(const Skeleton& other) const;
  // Throws nrmf::Error when parents are out of order, names repeat or offsets are not finite.
  void validate() const;
};

constexpr int kCanonicalJoints = 22;
constexpr int kModelledJoints = kCanonicalJoints - 1;  // the non-root joints the fields model (DESIGN §2)

// SMPL-22 topology with an adult T-pose rest (legs down, arms along +-X, facing +Z).
const Skeleton& canonical_body();
// Unit rest directions of the canonical T-pose; zero for the root.
const std::vector<Eigen::Vector3d>& canonical_rest_directions();

}  // namespace nrmf
