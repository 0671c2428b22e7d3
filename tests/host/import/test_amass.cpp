// AMASS .npz import (host/import/amass.cpp): a file written by Python's zipfile reads as expected,
// a motion exported to AMASS conventions imports back exactly, SMPL model bodies follow betas, and
// bad archives are refused with a reason.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>

#include "host/motion/motion_formats.hpp"
#include "host/import/amass.hpp"
#include "host/import/import.hpp"
#include "host/io/npy.hpp"
#include "host/io/npz.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/synthetic.hpp"
#include "kernels/error.hpp"
#include "kernels/so3/so3.hpp"
#include "test_support.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

const Eigen::Matrix3d kC = (Eigen::Matrix3d() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished();  // Z up -> Y up

// The motion in AMASS conventions: SMPL+H poses (52 joints, hands zero), Z-up trans, a frame rate key.
npz::Members to_amass(const Motion& m, const Vector3d& J0, const std::string& rate_key, double fps) {
  npy::Array poses{{m.frames, 156}, std::vector<double>(size_t(m.frames) * 156, 0.0)};
  npy::Array trans{{m.frames, 3}, {}};
  for (int t = 0; t < m.frames; ++t) {
    for (int j = 0; j < 22; ++j) {
      Quatd q = m.rotation(t, j);
      if (j == 0) q = so3::quat_from_matrix(Eigen::Matrix3d(kC.transpose())) * q;
      const Vector3d a = so3::log_quat(q);
      for (int k = 0; k < 3; ++k) poses.data[size_t(t) * 156 + 3 * j + k] = a[k];
    }
    const Vector3d tr = kC.transpose() * m.root[size_t(t)] - J0;
    trans.data.insert(trans.data.end(), {tr.x(), tr.y(), tr.z()});
  }
  return {{"poses", npy::format(poses, true)},
          {"trans", npy::format(trans, true)},
          {"betas", npy::format(npy::Array{{16}, std::vector<double>(16, 0.0)}, true)},
          {rate_key, npy::format(npy::Array{{}, {fps}}, true)}};
}

void expect_refused(const std::string& bytes, const AmassBody& body, const std::string& fragment) {
  try {
    amass_motion(npz::parse(bytes, "bad.npz"), body, "bad.npz");
    ADD_FAILURE() << "accepted; expected: " << fragment;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Amass, ReadsAnArchiveWrittenByPythonZipfile) {
  // fuzz/seeds/amass/walk10.npz: 10 frames at 60 fps, poses deflated, the rest stored.
  const npz::Members f = npz::read(NRMF_SOURCE_DIR "/fuzz/seeds/amass/walk10.npz");
  ASSERT_EQ(f.size(), 4u);
  const npy::Array poses = npy::parse(f.at("poses"), "poses");
  const Motion m = amass_motion(f, amass_body_of(canonical_body()), "walk10.npz");
  EXPECT_EQ(m.frames, 5);  // 0 .. 0.15 s at 30 fps
  // Output frame 2 is source frame 4 exactly.
  for (int j = 1; j < 22; ++j) {
    const double* a = &poses.data[4 * 156 + 3 * j];
    EXPECT_LT(so3::geodesic_distance(m.rotation(2, j), so3::exp_quat(Vector3d(a[0], a[1], a[2]))), 1e-9) << j;
  }
  const double* r = &poses.data[0];
  const Quatd root = so3::quat_from_matrix(kC) * so3::exp_quat(Vector3d(r[0], r[1], r[2]));
  EXPECT_LT(so3::geodesic_distance(m.rotation(0, 0), root), 1e-9);
  // trans (0, 0, 0.9) in Z-up is 0.9 m up in Y-up.
  EXPECT_LT((m.root[0] - Vector3d(0, 0.9, 0)).norm(), 1e-12);
}

TEST(Amass, ExportedMotionImportsBackExactlyAtAnyRateKey) {
  const Motion m = synthetic_walk(40);
  const AmassBody body = amass_body_of(m.skeleton);
  for (const bool deflate : {false, true})
    for (const char* key : {"mocap_framerate", "mocap_frame_rate"}) {
      const std::string bytes = npz::format(to_amass(m, Vector3d::Zero(), key, 30.0), deflate);
      const Motion back = amass_motion(npz::parse(bytes, "walk.npz"), body, "walk.npz");
      ASSERT_EQ(back.frames, m.frames);
      const auto a = m.joint_positions(), b = back.joint_positions();
      double worst = 0;
      for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (a[i] - b[i]).norm());
      EXPECT_LT(worst, 1e-9) << key << (deflate ? " deflated" : " stored");
    }
}

TEST(Amass, WrittenArchivesHoldSmplMembersAndReadBackToTheMotion) {
  // nrmf's own AMASS-style output (amass_members, through libzip) against the reference export
  // above and against the importer.
  Motion m = synthetic_walk(40);
  m.skeleton.offsets[0] = Vector3d(0.01, 0.02, -0.03);  // a pelvis rest joint off the origin moves trans
  const npz::Members f = npz::parse(npz::format(amass_members(m, "female", {0.5, -1.0}), true), "out.npz");
  const npy::Array poses = npy::parse(f.at("poses"), "poses"), root = npy::parse(f.at("root_orient"), "root_orient"),
                   body = npy::parse(f.at("pose_body"), "pose_body"), trans = npy::parse(f.at("trans"), "trans"),
                   rate = npy::parse(f.at("mocap_frame_rate"), "rate"), betas = npy::parse(f.at("betas"), "betas");
  EXPECT_EQ(poses.shape, (std::vector<long>{40, 66}));
  EXPECT_EQ(root.shape, (std::vector<long>{40, 3}));
  EXPECT_EQ(body.shape, (std::vector<long>{40, 63}));
  EXPECT_EQ(trans.shape, (std::vector<long>{40, 3}));
  EXPECT_EQ(rate.data, std::vector<double>{30.0});
  EXPECT_EQ(betas.data, (std::vector<double>{0.5, -1.0}));
  EXPECT_NE(f.at("gender").find("<U6"), std::string::npos);
  EXPECT_NE(f.at("gender").find(std::string("f\0\0\0e\0\0\0m", 9)), std::string::npos) << "UTF-32 text";
  const npy::Array ref = npy::parse(to_amass(m, m.skeleton.offsets[0], "mocap_frame_rate", 30.0).at("poses"), "ref");
  for (int t = 0; t < 40; ++t)
    for (int k = 0; k < 66; ++k) {
      const double v = poses.data[size_t(t) * 66 + k];
      EXPECT_NEAR(v, ref.data[size_t(t) * 156 + k], 1e-12);
      EXPECT_EQ(v, k < 3 ? root.data[size_t(t) * 3 + k] : body.data[size_t(t) * 63 + k - 3]);
    }
  const Motion back = amass_motion(f, amass_body_of(m.skeleton), "out.npz");
  const auto a = m.joint_positions(), b = back.joint_positions();
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (a[i] - b[i]).norm());
  EXPECT_LT(worst, 1e-9);
}

TEST(Amass, ModelBodiesFollowBetasAndPlaceThePelvisAtJ0PlusTrans) {
  // A fake SMPL model: one vertex per joint, J_regressor picking them (plus two spare rows).
  const Skeleton& s = canonical_body();
  const AmassBody rest = amass_body_of(s);
  const long V = 22, K = 2;
  npy::Array vt{{V, 3}, {}}, sd{{V, 3, K}, std::vector<double>(size_t(V * 3 * K), 0.0)},
      jr{{24, V}, std::vector<double>(size_t(24 * V), 0.0)};
  const Vector3d J0(0.01, -0.2, 0.02);
  for (long n = 0; n < V; ++n) {
    const Vector3d p = rest.rest[size_t(n)] + J0;
    vt.data.insert(vt.data.end(), {p.x(), p.y(), p.z()});
    sd.data[size_t((n * 3 + 1) * K + 0)] = p.y() - J0.y();  // beta 0 scales heights about the pelvis
    jr.data[size_t(n * V + n)] = 1.0;
  }
  const std::string model = (test::scratch("amass_model") / "smpl.npz").string();
  io::write_file_atomic(
      model,
      npz::format({{"v_template", npy::format(vt, true)}, {"shapedirs", npy::format(sd, true)}, {"J_regressor", npy::format(jr, true)}},
                  true));
  const AmassBody body = read_amass_body(model);
  ASSERT_TRUE(body.from_model);
  Motion m = synthetic_walk(10);
  npz::Members f = to_amass(m, J0, "mocap_framerate", 30.0);
  f["betas"] = npy::format(npy::Array{{16}, {0.5, 3.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0}}, true);
  const Motion out = amass_motion(f, body, "shaped.npz");
  // Heights grow by half (beta 0 = 0.5); beta 1 has no direction in this model and is ignored.
  const int knee = s.index_of("left_knee");
  EXPECT_NEAR(out.skeleton.offsets[size_t(knee)].y(), 1.5 * s.offsets[size_t(knee)].y(), 1e-12);
  EXPECT_NEAR(out.skeleton.offsets[size_t(knee)].x(), s.offsets[size_t(knee)].x(), 1e-12);
  // The pelvis sits at C (J_0 + trans), which is where the motion had it.
  for (int t = 0; t < m.frames; ++t) EXPECT_LT((out.root[size_t(t)] - m.root[size_t(t)]).norm(), 1e-9) << t;
}

TEST(Amass, BadArchivesAreRefusedWithAReason) {
  const Motion m = synthetic_walk(8);
  const AmassBody body = amass_body_of(m.skeleton);
  npz::Members f = to_amass(m, Vector3d::Zero(), "mocap_framerate", 120.0);
  f.erase("mocap_framerate");
  expect_refused(npz::format(f, false), body, "nrmf does not guess");
  f = to_amass(m, Vector3d::Zero(), "mocap_framerate", 0.0);
  expect_refused(npz::format(f, false), body, "frame rate in 1..1000");
  f = to_amass(m, Vector3d::Zero(), "mocap_framerate", 30.0);
  f["poses"] = npy::format(npy::Array{{8, 50}, std::vector<double>(400, 0.0)}, true);
  expect_refused(npz::format(f, false), body, "at least 22 joints");

  const std::string good = npz::format(to_amass(m, Vector3d::Zero(), "mocap_framerate", 30.0), true);
  std::string flipped = good;
  flipped[60] ^= 0x40;  // inside the first member's data
  expect_refused(flipped, body, "");
  expect_refused(good.substr(0, good.size() / 2), body, "end-of-central-directory");
  // A member claiming to inflate to 1 GiB from a few hundred bytes.
  std::string bomb = good;
  const size_t cd = bomb.find("PK\x01\x02");
  bomb[cd + 24] = 0, bomb[cd + 25] = 0, bomb[cd + 26] = 0, bomb[cd + 27] = 0x40;
  expect_refused(bomb, body, "implausible size");
  expect_refused("not a zip file at all, but long enough to be looked at", body, "end-of-central-directory");
}

TEST(Amass, ConvertNeedsASkeletonAndThenWritesCanonicalBvh) {
  const auto dir = test::scratch("amass_cli");
  const std::string in = NRMF_SOURCE_DIR "/fuzz/seeds/amass/walk10.npz";
  EXPECT_THROW(
      {
        try {
          import_file(in);
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("--skeleton"), std::string::npos) << e.what();
          throw;
        }
      },
      Error);
  bvh::write(to_bvh(synthetic_walk(3)), (dir / "body.bvh").string());
  const Imported im = import_file(in, false, (dir / "body.bvh").string());
  EXPECT_EQ(im.report.profile, "amass");
  EXPECT_EQ(im.report.source_fps, 60.0);
  EXPECT_EQ(im.report.source_frames, 10);
  EXPECT_EQ(im.motion.frames, 5);
}
