// BVH reader/writer: nesting, channel orders, position channels, end sites, CRLF/TAB, angles
// beyond 180 deg, round trips, and errors that name the file and line.
#include <gtest/gtest.h>

#include "host/io/bvh.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/motion.hpp"
#include "host/motion/motion_formats.hpp"
#include "host/motion/synthetic.hpp"
#include "kernels/error.hpp"
#include "test_support.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

// Three levels below the root, three rotation orders, a non-root joint with position channels,
// TABs, CRLF line endings and an angle of 370 deg.
const char* kSample =
    "HIERARCHY\r\nROOT Base\r\n{\r\n\tOFFSET 0 0 0\r\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n"
    "\tJOINT Upper Arm\r\n\t{\r\n\t\tOFFSET 1 0 0\r\n\t\tCHANNELS 3 Yrotation Xrotation Zrotation\r\n"
    "\t\tJOINT Slider\r\n\t\t{\r\n\t\t\tOFFSET 0 2 0\r\n\t\t\tCHANNELS 4 Yposition Xrotation Yrotation Zrotation\r\n"
    "\t\t\tJOINT Tip\r\n\t\t\t{\r\n\t\t\t\tOFFSET 0 0 3\r\n\t\t\t\tCHANNELS 3 Xrotation Zrotation Yrotation\r\n"
    "\t\t\t\tEnd Site\r\n\t\t\t\t{\r\n\t\t\t\t\tOFFSET 0 0 1\r\n\t\t\t\t}\r\n\t\t\t}\r\n\t\t}\r\n\t}\r\n}\r\n"
    "MOTION\r\nFrames:\t2\r\nFrame Time:\t0.0333333\r\n"
    "0.5 1 -2 10 20 30 370 -45 5 2.5 1 2 3 90 0 -90\r\n"
    "0.6 1.1 -2.1 -190 15 25 0 0 0 2.25 4 5 6 +1e1 -0 7\r\n";

std::string sample_with(const std::string& motion_lines, int frames) {
  std::string s = kSample;
  s = s.substr(0, s.find("MOTION"));
  return s + "MOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: 0.0333333\n" + motion_lines;
}

void expect_error(const std::string& text, const std::string& fragment) {
  try {
    bvh::parse(text, "sample.bvh");
    ADD_FAILURE() << "no error for: " << fragment;
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("sample.bvh:"), std::string::npos) << m;
    EXPECT_NE(m.find(fragment), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << "error must be one line: " << m;
  }
}

}  // namespace

TEST(Bvh, ParsesHierarchyAndMotion) {
  const bvh::File f = bvh::parse(kSample, "sample.bvh");
  ASSERT_EQ(f.joints.size(), 5u);
  EXPECT_EQ(f.joints[1].name, "Upper Arm");
  EXPECT_EQ(f.joints[3].parent, 2);
  EXPECT_TRUE(f.joints[4].end_site);
  EXPECT_EQ(f.channel_count(), 16);
  EXPECT_EQ(f.frames, 2);
  EXPECT_NEAR(f.frame_time, 0.0333333, 1e-12);
  EXPECT_DOUBLE_EQ(f.values[16 + 13], 10.0);  // "+1e1"
}

TEST(Bvh, EvaluateComposesChannelsInListedOrder) {
  const bvh::File f = bvh::parse(kSample, "sample.bvh");
  std::vector<Quatd> r(f.joints.size());
  std::vector<Vector3d> t(f.joints.size());
  bvh::evaluate(f, 0, r.data(), t.data());
  const double d = M_PI / 180;
  using so3::Axis;
  const Eigen::Matrix3d root =
      so3::axis_rotation(Axis::Z, 10 * d) * so3::axis_rotation(Axis::X, 20 * d) * so3::axis_rotation(Axis::Y, 30 * d);
  EXPECT_LT((so3::matrix_from_quat(r[0]) - root).norm(), 1e-12);
  const Eigen::Matrix3d arm =
      so3::axis_rotation(Axis::Y, 10 * d) * so3::axis_rotation(Axis::X, -45 * d) * so3::axis_rotation(Axis::Z, 5 * d);
  EXPECT_LT((so3::matrix_from_quat(r[1]) - arm).norm(), 1e-12);  // 370 deg == 10 deg
  // Position channels replace the offset component they name, the rest stays.
  EXPECT_LT((t[0] - Vector3d(0.5, 1, -2)).norm(), 1e-15);
  EXPECT_LT((t[2] - Vector3d(0, 2.5, 0)).norm(), 1e-15);
  EXPECT_LT((t[1] - Vector3d(1, 0, 0)).norm(), 1e-15);
}

TEST(Bvh, WriterRoundTrips) {
  const bvh::File f = bvh::parse(kSample, "sample.bvh");
  const bvh::File g = bvh::parse(bvh::format(f), "written.bvh");
  ASSERT_EQ(g.joints.size(), f.joints.size());
  for (size_t j = 0; j < f.joints.size(); ++j) {
    EXPECT_EQ(g.joints[j].name, f.joints[j].name);
    EXPECT_EQ(g.joints[j].parent, f.joints[j].parent);
    EXPECT_EQ(g.joints[j].channels, f.joints[j].channels);
    EXPECT_LT((g.joints[j].offset - f.joints[j].offset).norm(), 1e-12);
  }
  ASSERT_EQ(g.values.size(), f.values.size());
  for (size_t i = 0; i < f.values.size(); ++i) EXPECT_NEAR(g.values[i], f.values[i], 1e-9);
  EXPECT_NEAR(g.frame_time, f.frame_time, 1e-12);
}

TEST(Bvh, RealFileRoundTrips) {
  const std::string path = test::data_file("cmu/05_01.bvh");
  NRMF_REQUIRE_DATA(path);
  const bvh::File f = bvh::read(path);
  const bvh::File g = bvh::parse(bvh::format(f), "written.bvh");
  ASSERT_EQ(g.values.size(), f.values.size());
  double worst = 0;
  for (size_t i = 0; i < f.values.size(); ++i) worst = std::max(worst, std::abs(g.values[i] - f.values[i]));
  EXPECT_LT(worst, 1e-6);
}

TEST(Bvh, MotionWriterReproducesForwardKinematics) {
  const Motion m = synthetic_walk(40);
  const bvh::File f = bvh::parse(bvh::format(to_bvh(m)), "walk.bvh");
  const Skeleton s = bvh::skeleton(f, 1.0, false);
  ASSERT_EQ(s.size(), kCanonicalJoints);
  const auto P = m.joint_positions();
  std::vector<Quatd> r(f.joints.size());
  std::vector<Vector3d> t(f.joints.size());
  for (int k = 0; k < m.frames; ++k) {
    bvh::evaluate(f, k, r.data(), t.data());
    // Re-run FK from the parsed channels, joints matched by name.
    std::vector<Quatd> G(f.joints.size());
    std::vector<Vector3d> Pf(f.joints.size());
    for (size_t j = 0; j < f.joints.size(); ++j) {
      const int p = f.joints[j].parent;
      G[j] = p < 0 ? r[j] : G[p] * r[j];
      Pf[j] = p < 0 ? t[j] : Vector3d(Pf[p] + so3::act(G[p], t[j]));
    }
    for (int j = 0; j < kCanonicalJoints; ++j)
      EXPECT_LT((Pf[f.index_of(m.skeleton.names[j])] - P[size_t(k) * kCanonicalJoints + j]).norm(), 1e-9);
  }
  // The canonical root carries a zero OFFSET (DESIGN §3).
  EXPECT_EQ(f.joints[0].offset, Vector3d::Zero());
}

TEST(Bvh, ErrorsNameFileAndLine) {
  std::string good = kSample;
  expect_error(good.substr(0, good.size() - 30), "frame has");
  expect_error(sample_with("1 2 3\n", 1), ":29: frame has 3 values, expected 16");
  expect_error(sample_with("0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n", 1), "more than 16");
  expect_error(sample_with("0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n", 2), "truncated");
  expect_error(sample_with("0 0 0 0 0 0 0 0 abc 0 0 0 0 0 0 0\n", 1), "'abc'");
  expect_error(sample_with("0 0 0 0 0 0 0 0 nan 0 0 0 0 0 0 0\n", 1), "not finite");
  std::string bad_channel = kSample;
  bad_channel.replace(bad_channel.find("Yrotation Xrotation Zrotation"), 9, "Wrotation");
  expect_error(bad_channel, ":9: unknown channel 'Wrotation'");
  expect_error("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\n", "unexpected end of file");
  expect_error("HIERARCH\n", "expected 'HIERARCHY'");
  EXPECT_THROW(bvh::read("/nonexistent/file.bvh"), Error);
}

TEST(Bvh, HostileHeadersAreBoundedAndWritersRefuseNaN) {
  std::string deep = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n";
  for (int i = 0; i < 300; ++i) deep += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  expect_error(deep, "deeper than 256");
  expect_error(sample_with("0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n", 100000000), "header announces 100000000 frames");
  std::string bin = sample_with("0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n", 1);
  bin.replace(bin.find("HIERARCHY"), 9, "\x01\xff\x7f");
  expect_error(bin, "found '\\x01\\xff\\x7f'");
  bvh::File f = bvh::parse(kSample, "sample.bvh");
  f.values[20] = std::nan("");
  EXPECT_THROW(bvh::format(f), Error);
}
