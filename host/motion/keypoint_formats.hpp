// 2-D keypoints in the layouts detectors write (docs/formats.md "Keypoints"): OpenPose BODY_25,
// COCO-18 (OpenPose's, 3DPW's) and COCO-17, with or without a confidence column, mapped onto the
// canonical 22 joints that fit2d reprojects.
#pragma once

#include <string>

#include "host/io/npy.hpp"

namespace nrmf {

enum class KeypointFormat { Auto, Canonical, Body25, Coco18, Coco17 };
// "auto" (by the keypoint count: 22, 25, 18, 17), "canonical", "body25", "coco18", "coco17".
KeypointFormat parse_keypoint_format(const std::string& name);
const char* keypoint_format_name(KeypointFormat f);

// (T, K, 3) as (u, v, confidence) or (T, K, 2) with confidence 1 -> (T, 22, 3). A canonical joint
// the format has no point for gets confidence 0 (spine, collars; feet outside BODY_25); one that
// sits between two points (the pelvis of COCO, the neck of COCO-17, the head between the ears, the
// feet between BODY_25's toes) takes their midpoint and the smaller confidence. A point whose
// confidence or coordinates are NaN counts as missing. Throws nrmf::Error naming `source` on a
// shape no format has.
npy::Array canonical_keypoints(const npy::Array& kp, KeypointFormat format, const std::string& source);

}  // namespace nrmf
