// The result on the source's own rig: a round trip through the import reproduces the source, a
// changed canonical motion moves the rig's mapped joints onto it, unmapped joints and channel
// orders are kept, and a real CMU clip at 120 fps comes back within a millimetre.
#include <gtest/gtest.h>

#include "host/import/import.hpp"
#include "host/import/retarget.hpp"
#include "host/import/rig_out.hpp"
#include "host/motion/motion_formats.hpp"
#include "host/motion/synthetic.hpp"
#include "rig_fixtures.hpp"
#include "test_support.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

// The source's 22 mapped joint positions (nrmf's world, metres) of every frame.
std::vector<Vector3d> mapped(const bvh::File& f, const SourceProfile& p) {
  std::vector<int> frames(size_t(f.frames));
  for (int i = 0; i < f.frames; ++i) frames[size_t(i)] = i;
  SourceFk fk = source_fk(f, frames, p.metres_per_unit);
  rotate_world(fk, p.axes);
  return mapped_positions(p, f, fk);
}

double worst_distance(const std::vector<Vector3d>& a, const std::vector<Vector3d>& b) {
  EXPECT_EQ(a.size(), b.size());
  double w = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) w = std::max(w, (a[i] - b[i]).norm());
  return w;
}

}  // namespace

TEST(RigOut, RoundTripReproducesTheSourceRig) {
  const SourceProfile map = read_joint_map(std::string(NRMF_SOURCE_DIR) + "/maps/mixamo.json");
  const bvh::File src = test::mixamo_rig(synthetic_walk(40), map);
  const Imported im = import_bvh(src, "mixamo.bvh", false, &map);
  const RigOutput out = onto_source_rig(src, im, im.motion);
  ASSERT_EQ(out.file.joints.size(), src.joints.size());
  for (size_t j = 0; j < src.joints.size(); ++j) {
    EXPECT_EQ(out.file.joints[j].name, src.joints[j].name);
    EXPECT_EQ(out.file.joints[j].parent, src.joints[j].parent);
    EXPECT_EQ(out.file.joints[j].channels, src.joints[j].channels);
    EXPECT_TRUE(out.file.joints[j].offset == src.joints[j].offset);
  }
  EXPECT_LT(out.worst_residual_m, 1e-9);
  // Every channel as the source wrote it, to the angles' rounding (curves kept continuous).
  double worst = 0;
  for (size_t i = 0; i < src.values.size(); ++i) worst = std::max(worst, std::abs(out.file.values[i] - src.values[i]));
  EXPECT_LT(worst, 1e-6);
}

TEST(RigOut, MappedJointsFollowAChangedResultAndTheRestStay) {
  const SourceProfile map = read_joint_map(std::string(NRMF_SOURCE_DIR) + "/maps/mixamo.json");
  const bvh::File src = test::mixamo_rig(synthetic_walk(30), map);
  const Imported im = import_bvh(src, "mixamo.bvh", false, &map);
  Motion changed = im.motion;
  for (int t = 0; t < changed.frames; ++t) {
    changed.rotation(t, 4) = changed.rotation(t, 4) * so3::exp_quat<double>(Vector3d(0.6, 0, 0));      // left knee bends
    changed.rotation(t, 15) = changed.rotation(t, 15) * so3::exp_quat<double>(Vector3d(0, 0.5, 0.2));  // head turns
    changed.root[size_t(t)] += Vector3d(0.3, 0.05, -0.2);
  }
  const RigOutput out = onto_source_rig(src, im, changed);
  EXPECT_LT(out.worst_residual_m, 1e-9);
  EXPECT_LT(worst_distance(mapped(out.file, map), changed.joint_positions()), 1e-6);
  // The fingers' channels are the source's.
  const std::vector<int> first = src.first_channel();
  const int finger = src.index_of("mixamorig:LeftHandIndex2");
  for (int t = 0; t < src.frames; ++t)
    for (int c = 0; c < 3; ++c) {
      const size_t i = size_t(t) * src.channel_count() + first[size_t(finger)] + c;
      EXPECT_EQ(out.file.values[i], src.values[i]);
    }
}

TEST(RigOut, CmuClipAt120FpsComesBackWithinAMillimetre) {
  const std::string path = test::data_file("cmu/07_01.bvh");
  NRMF_REQUIRE_DATA(path);
  const bvh::File src = bvh::read(path);
  const Imported im = import_bvh(src, path);
  ASSERT_EQ(im.report.profile, "cmu");
  const RigOutput out = onto_source_rig(src, im, im.motion);
  EXPECT_LT(out.worst_residual_m, 1e-3) << "joint " << out.worst_joint;
  // At the source frames the result's 30 fps grid hits (every fourth), the rig's mapped joints are
  // the source's; between them the result is interpolated, as any 30 fps motion would be.
  const std::vector<Vector3d> want = mapped(src, im.profile), got = mapped(out.file, im.profile);
  double worst = 0;
  int compared = 0;
  const int J = kCanonicalJoints;
  for (int f = 1; f < src.frames; ++f) {
    const double tau = (f * snapped_frame_time(src.frame_time) - im.start_time) * kInternalFps;
    if (std::abs(tau - std::round(tau)) > 1e-6) continue;
    ++compared;
    for (int j = 0; j < J; ++j) worst = std::max(worst, (want[size_t(f * J + j)] - got[size_t(f * J + j)]).norm());
  }
  EXPECT_GT(compared, src.frames / 5);
  EXPECT_LT(worst, 1e-3);
}
