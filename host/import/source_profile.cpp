// Source skeleton profiles: the SMPL-22 mapping tables of the data README, units and reference poses.
#include "host/import/source_profile.hpp"

#include "kernels/error.hpp"

namespace nrmf {

namespace {

SourceProfile cmu() {
  SourceProfile p;
  p.name = "cmu";
  p.metres_per_unit = 0.0254 / 0.45;  // CMU ASF length unit (data README)
  p.reference = ReferencePose::ZeroRotation;
  const char* m[kCanonicalJoints] = {"Hips",        "LeftUpLeg",    "RightUpLeg",    "LowerBack", "LeftLeg",     "RightLeg",
                                     "Spine",       "LeftFoot",     "RightFoot",     "Neck",      "LeftToeBase", "RightToeBase",
                                     "Neck1",       "LeftShoulder", "RightShoulder", "Head",      "LeftArm",     "RightArm",
                                     "LeftForeArm", "RightForeArm", "LeftHand",      "RightHand"};
  for (int j = 0; j < kCanonicalJoints; ++j) p.map[j] = {m[j], ""};
  return p;
}

SourceProfile bandai() {
  SourceProfile p;
  p.name = "bandai";
  p.metres_per_unit = 0.01;
  p.reference = ReferencePose::Fixed;
  p.fixed_alignment = {
#include "host/import/bandai_alignment.inc"
  };
  const char* m[kCanonicalJoints] = {"Hips",       "UpperLeg_L", "UpperLeg_R", "Spine", "LowerLeg_L", "LowerLeg_R",
                                     "Spine",      "Foot_L",     "Foot_R",     "Chest", "Toes_L",     "Toes_R",
                                     "Neck",       "Shoulder_L", "Shoulder_R", "Head",  "UpperArm_L", "UpperArm_R",
                                     "LowerArm_L", "LowerArm_R", "Hand_L",     "Hand_R"};
  for (int j = 0; j < kCanonicalJoints; ++j) p.map[j] = {m[j], ""};
  p.map[6].midpoint_to = "Chest";  // spine2: midpoint of Spine and Chest (data README)
  return p;
}

SourceProfile canonical() {
  SourceProfile p;
  p.name = "canonical";
  p.metres_per_unit = 1.0;
  p.reference = ReferencePose::Identity;
  for (int j = 0; j < kCanonicalJoints; ++j) p.map[j] = {canonical_body().names[j], ""};
  return p;
}

bool has_all(const bvh::File& f, const SourceProfile& p) {
  for (const auto& s : p.map)
    if (f.index_of(s.joint) < 0 || (!s.midpoint_to.empty() && f.index_of(s.midpoint_to) < 0)) return false;
  return true;
}

}  // namespace

SourceProfile detect_profile(const bvh::File& f, const std::string& source, bool derive_alignment) {
  for (SourceProfile p : {canonical(), cmu(), bandai()})
    if (has_all(f, p)) {
      if (derive_alignment && p.reference == ReferencePose::Fixed) p.reference = ReferencePose::NeutralFrame;
      return p;
    }
  int joints = 0;
  for (const auto& j : f.joints) joints += j.end_site ? 0 : 1;
  throw Error(source + ": unsupported skeleton (root '" + f.joints[0].name + "', " + std::to_string(joints) +
              " joints); supported: canonical SMPL-22, CMU-31, Bandai-22");
}

}  // namespace nrmf
