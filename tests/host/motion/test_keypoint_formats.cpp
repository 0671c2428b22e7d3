// Detector keypoint layouts onto the canonical joints (host/motion/keypoint_formats): each format's
// points written here by their names in OpenPose's and COCO's documented orders land on the
// canonical joints of the same body part; midpoints, missing points and wrong shapes.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "host/motion/keypoint_formats.hpp"
#include "kernels/error.hpp"
#include "kernels/skeleton/skeleton.hpp"

using namespace nrmf;

namespace {

const std::vector<std::string> kBody25Names = {"Nose",   "Neck",    "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow",
                                               "LWrist", "MidHip",  "RHip",      "RKnee",  "RAnkle", "LHip",      "LKnee",
                                               "LAnkle", "REye",    "LEye",      "REar",   "LEar",   "LBigToe",   "LSmallToe",
                                               "LHeel",  "RBigToe", "RSmallToe", "RHeel"};
const std::vector<std::string> kCoco18Names = {"Nose",  "Neck",   "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist", "RHip",
                                               "RKnee", "RAnkle", "LHip",      "LKnee",  "LAnkle", "REye",      "LEye",   "REar",   "LEar"};
const std::vector<std::string> kCoco17Names = {"Nose",   "LEye",   "REye", "LEar", "REar",  "LShoulder", "RShoulder", "LElbow", "RElbow",
                                               "LWrist", "RWrist", "LHip", "RHip", "LKnee", "RKnee",     "LAnkle",    "RAnkle"};

// Image points of one body: each canonical joint at its own place, the named detector points where
// that body part is (ears and toes either side of the head and the foot, the neck's OpenPose point
// on the canonical neck).
std::map<std::string, Eigen::Vector2d> body_points(const std::vector<Eigen::Vector2d>& joint) {
  const Eigen::Vector2d side(6, 0), toe(0, 4);
  return {{"Neck", joint[12]},          {"RShoulder", joint[17]},       {"RElbow", joint[19]},
          {"RWrist", joint[21]},        {"LShoulder", joint[16]},       {"LElbow", joint[18]},
          {"LWrist", joint[20]},        {"MidHip", joint[0]},           {"RHip", joint[2]},
          {"RKnee", joint[5]},          {"RAnkle", joint[8]},           {"LHip", joint[1]},
          {"LKnee", joint[4]},          {"LAnkle", joint[7]},           {"REar", joint[15] - side},
          {"LEar", joint[15] + side},   {"LBigToe", joint[10] + toe},   {"LSmallToe", joint[10] - toe},
          {"RBigToe", joint[11] + toe}, {"RSmallToe", joint[11] - toe}, {"Nose", {-500, -500}},
          {"REye", {-600, -600}},       {"LEye", {-700, -700}},         {"LHeel", {-800, -800}},
          {"RHeel", {-900, -900}}};
}

npy::Array detector_array(const std::vector<std::string>& names, const std::vector<Eigen::Vector2d>& joint, double conf) {
  const auto pts = body_points(joint);
  npy::Array a{{1, long(names.size()), 3}, {}};
  for (const std::string& n : names) {
    const Eigen::Vector2d p = pts.at(n);
    a.data.insert(a.data.end(), {p.x(), p.y(), conf});
  }
  return a;
}

}  // namespace

TEST(KeypointFormats, EachFormatsNamedPointsLandOnTheirCanonicalJoints) {
  std::vector<Eigen::Vector2d> joint;
  for (int j = 0; j < kCanonicalJoints; ++j) joint.emplace_back(100 + 13.0 * j, 400 - 7.0 * j * j / 3);
  struct Case {
    KeypointFormat format;
    const std::vector<std::string>* names;
  };
  for (const Case& c : {Case{KeypointFormat::Body25, &kBody25Names}, Case{KeypointFormat::Coco18, &kCoco18Names},
                        Case{KeypointFormat::Coco17, &kCoco17Names}}) {
    const std::string f = keypoint_format_name(c.format);
    for (KeypointFormat asked : {c.format, KeypointFormat::Auto}) {
      const npy::Array out = canonical_keypoints(detector_array(*c.names, joint, 0.8), asked, "kp");
      ASSERT_EQ(out.shape, (std::vector<long>{1, kCanonicalJoints, 3})) << f;
      auto at = [&](int j) { return Eigen::Vector2d(out.data[size_t(3 * j)], out.data[size_t(3 * j + 1)]); };
      auto conf = [&](int j) { return out.data[size_t(3 * j + 2)]; };
      for (int j : {1, 2, 4, 5, 7, 8, 15, 16, 17, 18, 19, 20, 21}) {
        EXPECT_NEAR((at(j) - joint[size_t(j)]).norm(), 0, 1e-9) << f << " joint " << j;
        EXPECT_EQ(conf(j), 0.8) << f << " joint " << j;
      }
      // COCO has no mid-hip: the pelvis is the hips' midpoint; COCO-17 has no neck: the shoulders'.
      const Eigen::Vector2d pelvis = c.format == KeypointFormat::Body25 ? joint[0] : Eigen::Vector2d(0.5 * (joint[1] + joint[2]));
      EXPECT_NEAR((at(0) - pelvis).norm(), 0, 1e-9) << f;
      const Eigen::Vector2d neck = c.format == KeypointFormat::Coco17 ? Eigen::Vector2d(0.5 * (joint[16] + joint[17])) : joint[12];
      EXPECT_NEAR((at(12) - neck).norm(), 0, 1e-9) << f;
      // Feet only from BODY_25's toes; spine and collars from no format.
      for (int j : {10, 11}) EXPECT_EQ(conf(j) > 0, c.format == KeypointFormat::Body25) << f << " joint " << j;
      if (c.format == KeypointFormat::Body25) {
        for (int j : {10, 11}) EXPECT_NEAR((at(j) - joint[size_t(j)]).norm(), 0, 1e-9);
      }
      for (int j : {3, 6, 9, 13, 14}) EXPECT_EQ(conf(j), 0) << f << " joint " << j;
    }
  }
}

TEST(KeypointFormats, MidpointsTakeTheSmallerConfidenceAndMissingPointsStayMissing) {
  std::vector<Eigen::Vector2d> joint(kCanonicalJoints, Eigen::Vector2d(50, 60));
  npy::Array a = detector_array(kCoco18Names, joint, 0.9);
  a.data[3 * 16 + 2] = 0.4;          // REar: the head takes 0.4
  a.data[3 * 8 + 2] = std::nan("");  // RHip missing: the right hip and the pelvis
  a.data[3 * 4] = std::nan("");      // RWrist's u missing
  const npy::Array out = canonical_keypoints(a, KeypointFormat::Coco18, "kp");
  EXPECT_EQ(out.data[3 * 15 + 2], 0.4);
  EXPECT_EQ(out.data[3 * 2 + 2], 0.0);
  EXPECT_EQ(out.data[3 * 0 + 2], 0.0);
  EXPECT_EQ(out.data[3 * 21 + 2], 0.0);
  EXPECT_EQ(out.data[3 * 21], 0.0);
  // Two columns: confidence 1; a canonical (T, 22, 3) file is passed through as it is.
  npy::Array two{{2, 17, 2}, std::vector<double>(2 * 17 * 2, 3.0)};
  const npy::Array c2 = canonical_keypoints(two, KeypointFormat::Auto, "kp");
  EXPECT_EQ(c2.data[3 * 16 + 2], 1.0);
  npy::Array canon{{1, 22, 3}, std::vector<double>(66, 2.0)};
  EXPECT_EQ(canonical_keypoints(canon, KeypointFormat::Auto, "kp").data, canon.data);
}

TEST(KeypointFormats, ShapesNoFormatHasAreOneLineErrors) {
  EXPECT_THROW(canonical_keypoints(npy::Array{{2, 19, 3}, std::vector<double>(2 * 19 * 3, 0.0)}, KeypointFormat::Auto, "kp"), Error);
  EXPECT_THROW(canonical_keypoints(npy::Array{{2, 18, 3}, std::vector<double>(2 * 18 * 3, 0.0)}, KeypointFormat::Body25, "kp"), Error);
  EXPECT_THROW(canonical_keypoints(npy::Array{{2, 18, 4}, std::vector<double>(2 * 18 * 4, 0.0)}, KeypointFormat::Auto, "kp"), Error);
  EXPECT_THROW(canonical_keypoints(npy::Array{{36, 3}, std::vector<double>(36 * 3, 0.0)}, KeypointFormat::Auto, "kp"), Error);
  EXPECT_THROW(parse_keypoint_format("openpose"), Error);
  EXPECT_EQ(parse_keypoint_format("coco17"), KeypointFormat::Coco17);
}
