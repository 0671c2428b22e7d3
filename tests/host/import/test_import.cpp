// Import into the canonical body: canonical round trip, frame hygiene on the known data quirks,
// exact positions, twist preservation, resampling times and the T-pose rest of the output.
#include <gtest/gtest.h>

#include <fstream>

#include "host/motion/motion_formats.hpp"
#include "host/import/import.hpp"
#include "host/import/resample.hpp"
#include "host/import/source_profile.hpp"
#include "host/io/bvh.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/synthetic.hpp"
#include "kernels/error.hpp"
#include "test_support.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

double max_exact_error(const Imported& im) {
  const auto P = im.motion.joint_positions();
  double e = 0;
  for (int t = 0; t < im.motion.frames; ++t)
    if (im.exact[t])
      for (int j = 0; j < kCanonicalJoints; ++j)
        e = std::max(e, (P[size_t(t) * kCanonicalJoints + j] - im.source_positions[size_t(t) * kCanonicalJoints + j]).norm());
  return e;
}

bool covered(const std::vector<FrameRange>& ranges, int first, int last) {
  for (const auto& r : ranges)
    if (r.first <= first && r.last >= last) return true;
  return false;
}

}  // namespace

TEST(Import, CanonicalBvhIsIdentity) {
  const Motion m = synthetic_walk(60);
  const Imported im = import_bvh(bvh::parse(bvh::format(to_bvh(m)), "walk.bvh"), "walk.bvh");
  EXPECT_EQ(im.report.profile, "canonical");
  ASSERT_EQ(im.motion.frames, m.frames);
  for (int t = 0; t < m.frames; ++t)
    for (int j = 0; j < kCanonicalJoints; ++j) EXPECT_LT(so3::geodesic_distance(im.motion.rotation(t, j), m.rotation(t, j)), 1e-7);
  const auto P = m.joint_positions(), Q = im.motion.joint_positions();
  for (size_t i = 0; i < P.size(); ++i) EXPECT_LT((P[i] - Q[i]).norm(), 1e-9);
}

TEST(Import, UnknownSkeletonIsRefused) {
  const char* text =
      "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: "
      "1\nFrame Time: 0.1\n0 0 0\n";
  try {
    import_bvh(bvh::parse(text, "a.bvh"), "a.bvh");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unsupported skeleton"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("--map"), std::string::npos) << "says how to bring another skeleton in";
  }
}

namespace {

// The canonical BVH of a motion with its joints renamed by a shipped map, in that map's units.
bvh::File renamed_by_map(const Motion& m, const SourceProfile& map) {
  bvh::File f = to_bvh(m);
  const double unit = 1.0 / map.metres_per_unit;
  for (auto& j : f.joints) {
    j.offset *= unit;
    const int k = canonical_body().index_of(j.name);
    if (k >= 0) j.name = map.map[size_t(k)].joint;
  }
  const std::vector<int> first = f.first_channel();
  for (int t = 0; t < f.frames; ++t)
    for (size_t c = 0; c < f.joints[0].channels.size(); ++c)
      if (f.joints[0].channels[c] <= bvh::Channel::Zposition) f.values[size_t(t) * f.channel_count() + first[0] + c] *= unit;
  return bvh::parse(bvh::format(f), "renamed.bvh");
}

}  // namespace

TEST(Import, ShippedJointMapsBringOtherSkeletonsIn) {
  // A walk written as a Mixamo rig (centimetres) or as amc2bvh's CMU bone names (ASF units) reads
  // back, through the map, as the same canonical motion.
  const Motion m = synthetic_walk(40);
  const auto want = m.joint_positions();
  for (const char* name : {"mixamo", "cmu_amc2bvh"}) {
    const SourceProfile map = read_joint_map(std::string(NRMF_SOURCE_DIR) + "/maps/" + name + ".json");
    const bvh::File f = renamed_by_map(m, map);
    EXPECT_THROW(import_bvh(f, "renamed.bvh"), Error) << name << ": not a skeleton nrmf knows without the map";
    const Imported im = import_bvh(f, "renamed.bvh", false, &map);
    EXPECT_EQ(im.report.profile, map.name);
    const auto got = im.motion.joint_positions();
    ASSERT_EQ(got.size(), want.size());
    double worst = 0;
    for (size_t i = 0; i < got.size(); ++i) worst = std::max(worst, (got[i] - want[i]).norm());
    EXPECT_LT(worst, 1e-5) << name;
  }
}

TEST(Import, JointMapsTurnOtherAxesUpright) {
  // The same walk captured in a Z-up world facing -Y (rest offsets, rotations and root all turned
  // by Rx(+90 deg)), brought back by a map that says so.
  const Motion m = synthetic_walk(30);
  const Eigen::Matrix3d A = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitX()).toRotationMatrix();
  const Quatd a = so3::quat_from_matrix(A);
  Motion z = m;
  for (auto& o : z.skeleton.offsets) o = A * o;
  for (auto& r : z.root) r = A * r;
  for (auto& q : z.local) q = so3::canonical_hemisphere(a * q * so3::inverse(a));
  const auto dir = test::scratch("import_axes");
  SourceProfile map = read_joint_map(std::string(NRMF_SOURCE_DIR) + "/maps/mixamo.json");
  const bvh::File f = renamed_by_map(z, map);
  std::string text = io::read_file(std::string(NRMF_SOURCE_DIR) + "/maps/mixamo.json");
  text.insert(text.find('{') + 1, "\"up\": \"+z\", \"forward\": \"-y\",");
  std::ofstream(dir / "z.json") << text;
  const SourceProfile zmap = read_joint_map((dir / "z.json").string());
  EXPECT_TRUE(zmap.axes.isApprox(A.transpose(), 1e-12));
  const auto want = m.joint_positions(), got = import_bvh(f, "z.bvh", false, &zmap).motion.joint_positions();
  double worst = 0;
  for (size_t i = 0; i < got.size(); ++i) worst = std::max(worst, (got[i] - want[i]).norm());
  EXPECT_LT(worst, 1e-5);
  std::ofstream(dir / "bad.json") << "{\"up\": \"+z\", \"forward\": \"-z\", \"joints\": {}}";
  EXPECT_THROW(read_joint_map((dir / "bad.json").string()), Error);
}

TEST(Import, BadJointMapsAreRefusedWithAReason) {
  const auto dir = test::scratch("import_maps");
  auto refused = [&](const std::string& text, const std::string& fragment) {
    std::ofstream(dir / "m.json") << text;
    try {
      read_joint_map((dir / "m.json").string());
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  refused("{", "not valid JSON");
  refused("{\"joints\": 3}", "needs a \"joints\" object");
  refused("{\"joints\": {\"pelvis\": \"Hips\"}}", "no source joint for left_hip");
  refused("{\"metres_per_unit\": -1, \"joints\": {}}", "positive number");
  refused("{\"reference\": \"a-pose\", \"joints\": {}}", "\"t-pose\"");
  const SourceProfile mixamo = read_joint_map(std::string(NRMF_SOURCE_DIR) + "/maps/mixamo.json");
  // A file that lacks some of the map's joints names them.
  bvh::File f = renamed_by_map(synthetic_walk(10), mixamo);
  for (auto& j : f.joints)
    if (j.name == "mixamorig:LeftToeBase") j.name = "mixamorig:LeftToe_End";
  try {
    import_bvh(f, "x.bvh", false, &mixamo);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("mixamorig:LeftToeBase"), std::string::npos) << e.what();
  }
}

TEST(Import, SnapsRoundedFrameTimes) {
  EXPECT_DOUBLE_EQ(snapped_frame_time(0.0333333), 1.0 / 30);
  EXPECT_DOUBLE_EQ(snapped_frame_time(0.0083333), 1.0 / 120);
  EXPECT_DOUBLE_EQ(snapped_frame_time(0.041), 0.041);
}

TEST(Import, ResampleHitsExactTimesAndInterpolates) {
  // Samples at 0, 0.1, 0.2 s rotating about Z at 1 rad/s; output at 30 fps.
  std::vector<double> times = {0.0, 0.1, 0.2};
  std::vector<Vector3d> root = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  std::vector<Quatd> rot;
  for (double t : times) rot.push_back(so3::exp_quat(Vector3d(0, 0, t)));
  const Resampled r = resample(times, root, rot, 1, 30.0);
  ASSERT_EQ(r.times.size(), 7u);
  for (size_t k = 0; k < r.times.size(); ++k) {
    const double t = k / 30.0;
    EXPECT_NEAR(r.root[k].x(), t * 10, 1e-9);
    EXPECT_NEAR(so3::log_quat(r.local[k]).z(), t, 1e-9);  // SLERP is exact for a constant-rate rotation
  }
  EXPECT_EQ(r.weight[3], 0.0);  // 0.1 s lands on a sample
}

TEST(Import, CmuDropsSyntheticFrameAndIsExact) {
  const std::string path = test::data_file("cmu/01_01.bvh");
  NRMF_REQUIRE_DATA(path);
  const Imported im = import_file(path);
  EXPECT_EQ(im.report.profile, "cmu");
  EXPECT_EQ(im.report.synthetic, std::vector<int>{0});
  EXPECT_TRUE(im.report.dropout.empty());
  EXPECT_EQ(im.motion.frames, (2751 - 1) / 4 + 1);  // real frames 1..2751 at 120 fps -> 30 fps
  EXPECT_LT(max_exact_error(im), 1e-6);
  // Units: a CMU adult's canonical thigh is 0.35-0.5 m long.
  const double thigh = im.motion.skeleton.offsets[4].norm();
  EXPECT_GT(thigh, 0.35);
  EXPECT_LT(thigh, 0.5);
}

TEST(Import, DropoutAndFrozenStretchesAreFound) {
  struct Case {
    const char* file;
    std::vector<int> dropout;
    int frozen_first, frozen_last;
  };
  const Case cases[] = {{"cmu/09_10.bvh", {1, 2, 3, 4}, -1, -1}, {"cmu/07_12.bvh", {1}, -1, -1}, {"cmu/06_02.bvh", {}, 640, 721},
                        {"cmu/03_02.bvh", {}, 11, 24},           {"cmu/08_07.bvh", {}, 1, 6},    {"cmu/01_07.bvh", {}, 3342, 3364}};
  for (const Case& c : cases) {
    const std::string path = test::data_file(c.file);
    NRMF_REQUIRE_DATA(path);
    const Imported im = import_file(path);
    EXPECT_EQ(im.report.dropout, c.dropout) << c.file;
    EXPECT_EQ(im.report.synthetic, std::vector<int>{0}) << c.file;
    if (c.frozen_first >= 0) {
      EXPECT_TRUE(covered(im.report.frozen_source, c.frozen_first + 1, c.frozen_last)) << c.file;
      EXPECT_FALSE(im.report.frozen.empty()) << c.file;
    }
    EXPECT_LT(max_exact_error(im), 1e-6) << c.file;
  }
}

TEST(Import, BandaiIsExactAndRestIsTPose) {
  const std::string path = test::data_file("bandai_namco/dataset-1_walk_normal_001.bvh");
  NRMF_REQUIRE_DATA(path);
  const Imported im = import_file(path);
  EXPECT_EQ(im.report.profile, "bandai");
  EXPECT_EQ(im.motion.frames, 195);
  EXPECT_TRUE(im.report.synthetic.empty());
  EXPECT_LT(max_exact_error(im), 1e-6);
  const Skeleton& s = im.motion.skeleton;
  // The canonical rest: legs down, left arm along +X, toes forward.
  EXPECT_LT(s.offsets[s.index_of("left_knee")].normalized().y(), -0.99);
  EXPECT_GT(s.offsets[s.index_of("left_elbow")].normalized().x(), 0.99);
  EXPECT_LT(s.offsets[s.index_of("right_wrist")].normalized().x(), -0.99);
  EXPECT_GT(s.offsets[s.index_of("left_foot")].z(), 0.05);
  // Heading: the subject's left is +X in the reference, so the left hip sits on +X of the pelvis.
  EXPECT_GT(s.offsets[s.index_of("left_hip")].x(), 0.03);
}

TEST(Import, TwistIsPreserved) {
  // CMU's wrist (LeftHand) only turns about the forearm axis: a twist no joint position shows.
  // The canonical wrist must carry the same rotation angle in every frame; a positional
  // retargeting would lose it.
  const std::string path = test::data_file("cmu/05_02.bvh");
  NRMF_REQUIRE_DATA(path);
  const bvh::File f = bvh::read(path);
  const Imported im = import_bvh(f, path);
  const int hand = f.index_of("LeftHand");
  std::vector<Quatd> r(f.joints.size());
  std::vector<Vector3d> t(f.joints.size());
  double worst = 0, range = 0;
  for (int k = 0; k < im.motion.frames; ++k) {
    bvh::evaluate(f, 1 + 4 * k, r.data(), t.data());
    const double src = 2 * so3::geodesic_distance(r[hand], Quatd::identity());
    const double can = 2 * so3::geodesic_distance(im.motion.rotation(k, canonical_body().index_of("left_wrist")), Quatd::identity());
    worst = std::max(worst, std::abs(src - can));
    range = std::max(range, src);
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(range, 0.1) << "the test needs a clip with visible wrist twist";
}

TEST(Import, JointsAtAnotherRateComeToThirtyAndBackWithTheirLength) {
  const Motion m = synthetic_walk(31);
  const std::vector<Vector3d> at30 = m.joint_positions();
  const int J = kCanonicalJoints;
  // 30 -> 60 fps: the even frames are the samples, the odd ones their midpoints; a hidden entry
  // hides the frames beside it.
  std::vector<Vector3d> x = at30;
  std::vector<double> w(x.size(), 1.0);
  w[size_t(10 * J + 4)] = 0;
  const int n60 = resample_joints(x, w, 31, J, 30, 60);
  ASSERT_EQ(n60, 61);
  for (int k = 0; k < n60; ++k) {
    const Vector3d want =
        k % 2 == 0 ? at30[size_t(k / 2 * J + 3)] : Vector3d(0.5 * (at30[size_t(k / 2 * J + 3)] + at30[size_t((k / 2 + 1) * J + 3)]));
    EXPECT_LT((x[size_t(k * J + 3)] - want).norm(), 1e-12) << k;
  }
  EXPECT_EQ(w[size_t(19 * J + 4)], 0.0);
  EXPECT_EQ(w[size_t(20 * J + 4)], 0.0);
  EXPECT_EQ(w[size_t(21 * J + 4)], 0.0);
  EXPECT_EQ(w[size_t(22 * J + 4)], 1.0);
  // And back: the samples again, exactly.
  std::vector<double> none;
  ASSERT_EQ(resample_joints(x, none, n60, J, 60, 30), 31);
  for (size_t i = 0; i < at30.size(); ++i) EXPECT_LT((x[i] - at30[i]).norm(), 1e-12);
  // 100 frames at 60 fps span 1.65 s: 51 frames at 30 fps cover it, and 100 come back.
  std::vector<Vector3d> y(size_t(100) * J, Vector3d::Zero());
  const int n30 = resample_joints(y, none, 100, J, 60, 30);
  EXPECT_EQ(n30, 51);
  EXPECT_GE(resample_joints(y, none, n30, J, 30, 60), 100);
}
