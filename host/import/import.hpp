// `nrmf convert`'s engine: any supported BVH -> the canonical 22-joint body at 30 fps in metres
// (DESIGN §3): frame hygiene, rest-pose alignment, resampling, and a report of what was done.
#pragma once

#include <array>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "host/import/clean.hpp"
#include "host/import/source_profile.hpp"
#include "host/motion/motion.hpp"

namespace nrmf {

struct ImportReport {
  std::string source, profile;
  double source_fps = 0;
  int source_frames = 0;
  std::vector<int> synthetic, dropout;        // dropped source frames
  std::vector<FrameRange> frozen_source;      // source frames of frozen runs
  std::vector<FrameRange> frozen;             // the same runs in output frames
  int reference_frame = -1;                   // source frame used as the reference pose, -1 for none
  std::map<std::string, double> hinge_twist;  // limb twist set by the hinge calibration (rad)
  int frames = 0;                             // output frames
  nlohmann::json to_json() const;
};

struct Imported {
  Motion motion;
  ImportReport report;
  // The source's mapped joint positions at the output times (output frames x 22): the reference
  // the import's accuracy is measured against; exact[k] says output time k hits a source frame.
  std::vector<Eigen::Vector3d> source_positions;
  std::vector<bool> exact;
  std::array<Quatd, kCanonicalJoints> alignment;  // rest-pose alignment used (see retarget.hpp)
  SourceProfile profile;                          // the source's units, axes and joint map
  double start_time = 0;                          // source time (s) of output frame 0
};

// 1/round(fps) when the file's frame time is a rounded 1/n (e.g. 0.0333333), else unchanged.
double snapped_frame_time(double frame_time);

// derive_alignment: see detect_profile.
// map: a user's joint map (read_joint_map) instead of the detected profile.
Imported import_bvh(const bvh::File& f, const std::string& source, bool derive_alignment = false, const SourceProfile* map = nullptr);
// A .bvh, or an AMASS .npz when `amass_skeleton` names its body (a BVH or an SMPL model .npz);
// joint_map: a MAP.json for a BVH of another skeleton.
Imported import_file(const std::string& path, bool derive_alignment = false, const std::string& amass_skeleton = "",
                     const std::string& joint_map = "");

}  // namespace nrmf
