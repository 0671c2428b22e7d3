// The user's own rig through the commands (docs/import.md): a Mixamo BVH denoised onto its own
// rig and read back by Blender's importer, the known frames of an in-betweened CMU clip kept at
// 120 fps, --map on every command that reads BVH, and the shipped map named for an unknown rig.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>

#include "cli_support.hpp"
#include "host/import/import.hpp"
#include "host/io/npy.hpp"
#include "host/motion/synthetic.hpp"
#include "rig_fixtures.hpp"
#include "test_support.hpp"

using namespace nrmf;
using namespace nrmf::test;
namespace fs = std::filesystem;
using Eigen::Vector3d;

namespace {

const std::string kMixamoMap = std::string(NRMF_SOURCE_DIR) + "/maps/mixamo.json";

// A noisy Mixamo walk: the fixture rig with every mapped joint's rotation jittered.
fs::path write_mixamo_walk(const fs::path& dir, int frames) {
  Motion m = synthetic_walk(frames);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0, 0.03);
  for (auto& q : m.local) q = (q * so3::exp_quat<double>(Vector3d(n(rng), n(rng), n(rng)))).normalized();
  const fs::path p = dir / "walk_mixamo.bvh";
  bvh::write(mixamo_rig(m, read_joint_map(kMixamoMap)), p.string());
  return p;
}

}  // namespace

TEST(RigCli, DenoisedMixamoRigImportsInBlenderOnTheResult) {
  NRMF_REQUIRE_BLENDER();
  const fs::path dir = scratch("rig_blender");
  const fs::path in = write_mixamo_walk(dir, 60);
  const fs::path out = dir / "clean.bvh", canon = dir / "clean_canonical.bvh", json = dir / "heads.json";
  const Result r = run("denoise --in " + in.string() + " --map " + kMixamoMap + " --out " + out.string() + " --bvh " + canon.string() +
                       " --backend cpu");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("on the input's rig"), std::string::npos) << r.err;
  const Result b = run_program("blender -b --factory-startup --python " + std::string(NRMF_SOURCE_DIR) +
                               "/tests/scripts/blender_bvh_heads.py -- " + out.string() + " " + json.string());
  ASSERT_EQ(b.code, 0) << b.err;
  const nlohmann::json heads = nlohmann::json::parse(io::read_file(json.string()));
  // Blender sees the source's joints (end sites become tails) under the source's parents.
  const bvh::File src = bvh::read(in.string());
  std::vector<std::string> names, parents;
  for (const bvh::Joint& j : src.joints)
    if (!j.end_site) names.push_back(j.name), parents.push_back(j.parent < 0 ? "" : src.joints[size_t(j.parent)].name);
  EXPECT_EQ(heads["bones"].get<std::vector<std::string>>(), names);
  EXPECT_EQ(heads["parents"].get<std::vector<std::string>>(), parents);
  EXPECT_EQ(heads["fps"].get<double>(), 30.0);
  // Its mapped bones' heads are the canonical result's joints (Blender: Z up, centimetres here).
  const Motion result = import_file(canon.string()).motion;
  const std::vector<Vector3d> want = result.joint_positions();
  ASSERT_EQ(heads["frames"].get<int>(), result.frames);
  const SourceProfile map = read_joint_map(kMixamoMap);
  double worst = 0;
  for (int f = 0; f < result.frames; ++f)
    for (int j = 0; j < kCanonicalJoints; ++j) {
      const auto it = std::find(names.begin(), names.end(), map.map[size_t(j)].joint);
      ASSERT_NE(it, names.end());
      const auto& h = heads["heads"][size_t(f)][size_t(it - names.begin())];
      const Vector3d p = Vector3d(h[0].get<double>(), h[2].get<double>(), -h[1].get<double>()) * map.metres_per_unit;
      worst = std::max(worst, (p - want[size_t(f * kCanonicalJoints + j)]).norm());
    }
  EXPECT_LT(worst, 1e-3) << "Blender's mapped joints are not the result's";
  // And the result is not the input: the denoiser changed the motion the rig carries.
  const std::vector<Vector3d> noisy = import_file(in.string(), false, "", kMixamoMap).motion.joint_positions();
  double moved = 0;
  for (size_t i = 0; i < want.size(); ++i) moved = std::max(moved, (noisy[i] - want[i]).norm());
  EXPECT_GT(moved, 5e-3);
}

TEST(RigCli, InbetweenKeepsTheKnownFramesOfACmuClipAtItsRate) {
  const std::string path = data_file("cmu/07_01.bvh");
  NRMF_REQUIRE_DATA(path);
  const fs::path dir = scratch("rig_inbetween");
  const fs::path out = dir / "filled.bvh", joints = dir / "filled.npy";
  const Result r = run("inbetween --in " + path + " --gap 30:45 --method slerp --out " + out.string() + " --joints " + joints.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const bvh::File src = bvh::read(path), got = bvh::read(out.string());
  ASSERT_EQ(got.frames, src.frames);
  EXPECT_EQ(got.frame_time, src.frame_time);
  ASSERT_EQ(got.joints.size(), src.joints.size());
  // Source frames up to canonical frame 29 and from 45 on are the file's own channels; the gap's
  // 120 fps frames are new.
  const Imported im = import_bvh(src, path);
  const int nc = src.channel_count();
  int kept = 0, changed = 0;
  for (int f = 0; f < src.frames; ++f) {
    const double tau = (f * snapped_frame_time(src.frame_time) - im.start_time) * kInternalFps;
    bool same = true;
    for (int c = 0; c < nc; ++c) same = same && got.values[size_t(f * nc + c)] == src.values[size_t(f * nc + c)];
    if (tau <= 29 || tau >= 45) {
      EXPECT_TRUE(same) << "known source frame " << f << " changed";
      kept += same;
    } else {
      changed += !same;
    }
  }
  EXPECT_GT(kept, 200);
  EXPECT_GT(changed, 40);
}

TEST(RigCli, MapOnEveryCommandThatReadsBvhAndTheShippedMapNamedWithout) {
  const fs::path dir = scratch("rig_map");
  const fs::path in = write_mixamo_walk(dir, 40);
  const std::string map = " --map " + kMixamoMap;
  const std::vector<std::string> commands = {
      "score --in " + in.string() + " --out " + (dir / "s.csv").string(),
      "project --in " + in.string() + " --iterations 2 --out " + (dir / "p.bvh").string(),
      "check --in " + in.string(),
      "inbetween --in " + in.string() + " --gap 10:20 --method slerp --out " + (dir / "i.bvh").string(),
      "denoise --in " + in.string() + " --out " + (dir / "d.npy").string(),
      "generate --from " + in.string() + " --frames 10 --out " + (dir / "g.bvh").string(),
  };
  for (const std::string& c : commands) {
    const Result without = run(c + " --backend cpu");
    EXPECT_EQ(without.code, 1) << c;
    EXPECT_NE(without.err.find("--map " + kMixamoMap), std::string::npos) << c << ": " << without.err;
    const Result with = run(c + map + " --backend cpu");
    EXPECT_EQ(with.code, 0) << c << ": " << with.err;
  }
  // generate --from a rig writes its motion on that rig.
  const bvh::File g = bvh::read((dir / "g.bvh").string()), src = bvh::read(in.string());
  ASSERT_EQ(g.joints.size(), src.joints.size());
  for (size_t j = 0; j < g.joints.size(); ++j) EXPECT_EQ(g.joints[j].name, src.joints[j].name);
  EXPECT_EQ(g.frames, 10);
}
