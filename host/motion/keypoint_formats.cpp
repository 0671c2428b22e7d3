// Detector keypoint layouts onto the canonical joints (keypoint_formats.hpp). Orders: OpenPose's
// doc/02_output.md (BODY_25, COCO-18) and the COCO keypoint task's 17.
#include "host/motion/keypoint_formats.hpp"

#include <array>
#include <cmath>
#include <vector>

#include "kernels/error.hpp"
#include "kernels/skeleton/skeleton.hpp"

namespace nrmf {

namespace {

// Per canonical joint: the format's point, or two whose midpoint it is; -1: none.
using Sources = std::array<std::array<int, 2>, kCanonicalJoints>;
constexpr std::array<int, 2> kNone = {-1, -1};
constexpr std::array<int, 2> one(int a) { return {a, a}; }
constexpr std::array<int, 2> two(int a, int b) { return {a, b}; }

// Canonical order: pelvis, l_hip, r_hip, spine1, l_knee, r_knee, spine2, l_ankle, r_ankle, spine3,
// l_foot, r_foot, neck, l_collar, r_collar, head, l_shoulder, r_shoulder, l_elbow, r_elbow,
// l_wrist, r_wrist.
constexpr Sources kBody25 = {one(8),      one(12), one(9), kNone, one(13),     one(10), kNone,  one(14), one(11), kNone,  two(19, 20),
                             two(22, 23), one(1),  kNone,  kNone, two(17, 18), one(5),  one(2), one(6),  one(3),  one(7), one(4)};
constexpr Sources kCoco18 = {two(8, 11), one(11), one(8), kNone, one(12),     one(9), kNone,  one(13), one(10), kNone,  kNone,
                             kNone,      one(1),  kNone,  kNone, two(16, 17), one(5), one(2), one(6),  one(3),  one(7), one(4)};
constexpr Sources kCoco17 = {two(11, 12), one(11),   one(12), kNone, one(13),   one(14), kNone,  one(15), one(16), kNone,  kNone,
                             kNone,       two(5, 6), kNone,   kNone, two(3, 4), one(5),  one(6), one(7),  one(8),  one(9), one(10)};

int count_of(KeypointFormat f) {
  switch (f) {
    case KeypointFormat::Canonical:
      return kCanonicalJoints;
    case KeypointFormat::Body25:
      return 25;
    case KeypointFormat::Coco18:
      return 18;
    case KeypointFormat::Coco17:
      return 17;
    case KeypointFormat::Auto:
      break;
  }
  return 0;
}

}  // namespace

KeypointFormat parse_keypoint_format(const std::string& name) {
  for (KeypointFormat f :
       {KeypointFormat::Auto, KeypointFormat::Canonical, KeypointFormat::Body25, KeypointFormat::Coco18, KeypointFormat::Coco17})
    if (name == keypoint_format_name(f)) return f;
  throw Error("--keypoint-format must be auto, canonical, body25, coco18 or coco17, not '" + name + "'");
}

const char* keypoint_format_name(KeypointFormat f) {
  switch (f) {
    case KeypointFormat::Auto:
      return "auto";
    case KeypointFormat::Canonical:
      return "canonical";
    case KeypointFormat::Body25:
      return "body25";
    case KeypointFormat::Coco18:
      return "coco18";
    case KeypointFormat::Coco17:
      return "coco17";
  }
  return "?";
}

npy::Array canonical_keypoints(const npy::Array& kp, KeypointFormat format, const std::string& source) {
  if (kp.shape.size() != 3 || (kp.shape[2] != 2 && kp.shape[2] != 3))
    throw Error(source + ": keypoints must be (frames, K, 3) as (u, v, confidence) or (frames, K, 2), found shape " +
                npy::shape_string(kp.shape));
  const long K = kp.shape[1], C = kp.shape[2];
  if (format == KeypointFormat::Auto) {
    for (KeypointFormat f : {KeypointFormat::Canonical, KeypointFormat::Body25, KeypointFormat::Coco18, KeypointFormat::Coco17})
      if (count_of(f) == K) format = f;
    if (format == KeypointFormat::Auto)
      throw Error(source + ": " + std::to_string(K) +
                  " keypoints per frame match no format (22 canonical, 25 BODY_25, 18 COCO-18, 17 COCO-17)");
  } else if (count_of(format) != K) {
    throw Error(source + ": --keypoint-format " + keypoint_format_name(format) + " has " + std::to_string(count_of(format)) +
                " keypoints per frame, the file " + std::to_string(K));
  }
  const Sources* map = format == KeypointFormat::Body25   ? &kBody25
                       : format == KeypointFormat::Coco18 ? &kCoco18
                       : format == KeypointFormat::Coco17 ? &kCoco17
                                                          : nullptr;
  // A canonical file with confidences is already what fit2d reads; checked_keypoints judges it.
  if (!map && C == 3) return kp;
  const long T = kp.shape[0];
  npy::Array out{{T, kCanonicalJoints, 3}, std::vector<double>(size_t(T) * kCanonicalJoints * 3, 0.0)};
  auto point = [&](long t, int k, double& u, double& v, double& c) {
    const double* p = &kp.data[size_t((t * K + k) * C)];
    u = p[0], v = p[1], c = C == 3 ? p[2] : 1.0;
    if (std::isnan(u) || std::isnan(v) || std::isnan(c)) u = v = c = 0;
  };
  for (long t = 0; t < T; ++t)
    for (int j = 0; j < kCanonicalJoints; ++j) {
      double* o = &out.data[size_t((t * kCanonicalJoints + j) * 3)];
      const std::array<int, 2> s = map ? (*map)[size_t(j)] : one(j);
      if (s[0] < 0) continue;
      double u0, v0, c0, u1, v1, c1;
      point(t, s[0], u0, v0, c0);
      point(t, s[1], u1, v1, c1);
      const double c = std::min(c0, c1);
      if (!(c > 0)) continue;
      o[0] = 0.5 * (u0 + u1), o[1] = 0.5 * (v0 + v1), o[2] = c;
    }
  return out;
}

}  // namespace nrmf
