// Rest-pose alignment of a source skeleton onto the canonical body (DESIGN §3): canonical global
// rotations are source globals times a constant per-joint alignment, so twist carries over, and
// canonical bone offsets are the least-squares fit of the source's mapped joint positions.
#pragma once

#include <array>
#include <vector>

#include "host/import/source_profile.hpp"
#include "host/io/bvh.hpp"

namespace nrmf {

// Source forward kinematics (all BVH joints, end sites included), lengths in metres.
struct SourceFk {
  int frames = 0, joints = 0;
  std::vector<Quatd> global;              // frames x joints
  std::vector<Eigen::Vector3d> position;  // frames x joints
};
SourceFk source_fk(const bvh::File& f, const std::vector<int>& frames, double metres_per_unit);
// The all-zero-rotation pose with every translation at its rest offset.
SourceFk source_rest_fk(const bvh::File& f, double metres_per_unit);

// Turns a source's world to nrmf's (SourceProfile::axes): every global rotation and position.
void rotate_world(SourceFk& fk, const Eigen::Matrix3d& axes);

// Positions of the 22 canonical joints taken from the source (midpoints for virtual joints).
std::vector<Eigen::Vector3d> mapped_positions(const SourceProfile& p, const bvh::File& f, const SourceFk& fk);

// The most neutral standing frame (limbs hanging, trunk upright) among fk's frames.
int most_neutral_frame(const std::vector<Eigen::Vector3d>& mapped, int frames);

struct Retargeted {
  Skeleton skeleton;                                   // canonical topology, per-sequence offsets
  std::vector<Eigen::Vector3d> root;                   // frames
  std::vector<Quatd> local;                            // frames x 22
  std::array<Quatd, kCanonicalJoints> alignment;       // A_j: canonical global = source global * A_j
  std::array<double, kCanonicalJoints> hinge_twist{};  // twist the hinge calibration applied (rad)
};

// Rotation Q minimising sum_k w_k |Q d_k - u_k|^2 (Kabsch, reflections excluded); needs two
// non-parallel pairs.
Eigen::Matrix3d kabsch(const std::vector<Eigen::Vector3d>& d, const std::vector<Eigen::Vector3d>& u, const std::vector<double>& w);

// `reference` holds one frame: the source in its reference pose (see ReferencePose).
Retargeted retarget(const SourceProfile& p, const bvh::File& f, const SourceFk& motion, const SourceFk& reference);

}  // namespace nrmf
