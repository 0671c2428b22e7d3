// What the importer knows about each supported source skeleton (DESIGN §3 and the data README):
// units, the SMPL-22 joint mapping and how to find a reference pose for rest-pose alignment.
#pragma once

#include <array>
#include <string>

#include "host/io/bvh.hpp"
#include "kernels/skeleton/skeleton.hpp"

namespace nrmf {

// A canonical joint is a source joint, or (Bandai spine2) the midpoint of two source joints that
// rotates with its canonical parent.
struct JointSource {
  std::string joint;        // source joint name
  std::string midpoint_to;  // non-empty: position is the midpoint of `joint` and this joint
};

enum class ReferencePose {
  Identity,      // input is already canonical: alignment is the identity
  ZeroRotation,  // the all-zero-rotation pose is an anatomical T-pose (CMU)
  NeutralFrame,  // the file's most neutral standing frame (how Bandai's fixed alignment is derived)
  Fixed,         // one alignment for a skeleton shared by every file (Bandai)
};

struct SourceProfile {
  std::string name;  // "cmu", "bandai", "canonical"
  double metres_per_unit = 1.0;
  ReferencePose reference = ReferencePose::Identity;
  std::array<JointSource, kCanonicalJoints> map;
  std::array<Quatd, kCanonicalJoints> fixed_alignment;  // used when reference == Fixed
  // Source world axes to nrmf's (Y up, the T-pose facing +Z): from a joint map's "up"/"forward".
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
};

// Picks the profile from the file's joint names; throws a one-line reason for unknown skeletons.
// With derive_alignment, a Fixed profile falls back to NeutralFrame (experiments/derive_alignment).
SourceProfile detect_profile(const bvh::File& f, const std::string& source, bool derive_alignment = false);

// A user's joint map (--map MAP.json, docs/import.md): {"name": ..., "metres_per_unit": ...,
// "reference": "t-pose" | "neutral-frame", "up": "+y", "forward": "+z" (source axes, signed),
// "joints": {canonical name: source joint, all 22}}.
SourceProfile read_joint_map(const std::string& path);
// The map's joints must all be in the file; throws naming the ones that are not.
void require_mapped_joints(const bvh::File& f, const SourceProfile& p, const std::string& source);

}  // namespace nrmf
