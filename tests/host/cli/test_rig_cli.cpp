// The user's own rig and units through the commands (docs/import.md): a Mixamo BVH denoised onto its own
// rig and read back by Blender's importer, the known frames of an in-betweened CMU clip kept at
// 120 fps, --map on every command that reads BVH, the shipped map named for an unknown rig, and
// millimetre, Z-up and wrong-unit inputs refused with their cure and converted by --units / --up.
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

namespace {

// float64, as NumPy writes a user's joints (in float32 a millimetre array is the metre one only to
// 1.2e-7 m).
void write_joints(const fs::path& p, const std::vector<Vector3d>& joints, int frames) {
  npy::Array a;
  a.shape = {frames, kCanonicalJoints, 3};
  for (const auto& q : joints) a.data.insert(a.data.end(), {q.x(), q.y(), q.z()});
  npy::write(a, p.string(), true);
}

std::vector<Vector3d> read_back(const fs::path& p) {
  const npy::Array a = npy::read(p.string());
  std::vector<Vector3d> out;
  for (size_t i = 0; i + 2 < a.data.size(); i += 3) out.emplace_back(a.data[i], a.data[i + 1], a.data[i + 2]);
  return out;
}

}  // namespace

TEST(InputFrameCli, MillimetreZUpAndWrongUnitInputsExitOneAndConvertWithTheFlags) {
  const fs::path dir = scratch("input_frame_cli");
  const Motion m = synthetic_walk(45);
  // The metre file is the millimetre one divided by 1000, as a user's would be: (x * 1000) / 1000
  // is not x in 2 % of doubles, and a denoised result does not keep a 1e-16 m difference small.
  std::vector<Vector3d> mm = m.joint_positions();
  for (auto& p : mm) p *= 1000;
  std::vector<Vector3d> metres = mm;
  for (auto& p : metres) p /= 1000;
  std::vector<Vector3d> zup = metres;
  for (auto& p : zup) p = Vector3d(p.x(), -p.z(), p.y());  // AMASS's Z up
  write_joints(dir / "m.npy", metres, m.frames);
  write_joints(dir / "mm.npy", mm, m.frames);
  write_joints(dir / "z.npy", zup, m.frames);
  const Result base = run("denoise --in " + (dir / "m.npy").string() + " --out " + (dir / "out_m.npy").string() + " --backend cpu");
  ASSERT_EQ(base.code, 0) << base.err;
  for (const auto& [name, hint, flag] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"mm", "looks like millimetres: divide by 1000 or pass --units mm", "--units mm"}, {"z", "up axis looks like +Z", "--up z"}}) {
    const fs::path in = dir / (name + ".npy"), out = dir / ("out_" + name + ".npy");
    const Result refused = run("denoise --in " + in.string() + " --out " + out.string() + " --backend cpu");
    EXPECT_EQ(refused.code, 1) << name;
    EXPECT_NE(refused.err.find(hint), std::string::npos) << refused.err;
    EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << "one line: " << refused.err;
    EXPECT_FALSE(fs::exists(out));
    const Result converted = run("denoise --in " + in.string() + " " + flag + " --out " + out.string() + " --backend cpu");
    ASSERT_EQ(converted.code, 0) << converted.err;
    const std::vector<Vector3d> want = read_back(dir / "out_m.npy"), got = read_back(out);
    ASSERT_EQ(got.size(), want.size());
    double worst = 0;
    for (size_t i = 0; i < got.size(); ++i) worst = std::max(worst, (got[i] - want[i]).norm());
    EXPECT_LT(worst, 1e-6) << name << ": the converted run is the metre Y-up run";
  }
  // A joint map with the wrong length unit: a 0.25 m body, refused with the map's cure.
  const fs::path rig = write_mixamo_walk(dir, 40), map = dir / "quarter.json";
  std::string text = io::read_file(kMixamoMap);
  text.replace(text.find("0.01"), 4, "0.0025");
  io::write_file_atomic(map.string(), text);
  const Result wrong = run("convert --in " + rig.string() + " --map " + map.string() + " --out " + (dir / "c.bvh").string());
  EXPECT_EQ(wrong.code, 1);
  EXPECT_NE(wrong.err.find("fix the map's metres_per_unit, or pass --units cm"), std::string::npos) << wrong.err;
  EXPECT_FALSE(fs::exists(dir / "c.bvh"));
  const Result fixed = run("convert --in " + rig.string() + " --map " + map.string() + " --units cm --out " + (dir / "c.bvh").string());
  EXPECT_EQ(fixed.code, 0) << fixed.err;
  EXPECT_NE(fixed.err.find("tall"), std::string::npos) << "convert reports the body's height: " << fixed.err;
}

TEST(InputFrameCli, CheckNamesWhatReadsAnArrayAndViewShowsGeneratedMotions) {
  const fs::path dir = scratch("check_use");
  npy::Array odd;
  odd.shape = {10, 24, 3};
  odd.data.assign(10 * 24 * 3, 0.0);
  npy::write(odd, (dir / "odd.npy").string());
  const Result r = run("check --in " + (dir / "odd.npy").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no nrmf command reads an array of shape (10,24,3)"), std::string::npos) << r.err;
  const Result g = run("generate --count 3 --frames 20 --seed 4 --out " + (dir / "g.npy").string() + " --backend cpu");
  ASSERT_EQ(g.code, 0) << g.err;
  const Result c = run("check --in " + (dir / "g.npy").string());
  EXPECT_EQ(c.code, 0) << c.err;
  EXPECT_NE(c.out.find("3 motions of 20 frames (generate's output): view"), std::string::npos) << c.out;
  const Result v = run("view " + (dir / "g.npy").string() + " --out " + (dir / "g.html").string());
  EXPECT_EQ(v.code, 0) << v.err;
  EXPECT_NE(v.err.find("3 motions, 20 frames"), std::string::npos) << v.err;
  write_joints(dir / "w.npy", synthetic_walk(30).joint_positions(), 30);
  const Result w = run("check --in " + (dir / "w.npy").string());
  EXPECT_NE(w.out.find("frames of joints (body"), std::string::npos) << w.out;
}

TEST(RigCli, ABatchOfRigsAndJointsComesBackAsRigsAndJoints) {
  const fs::path dir = scratch("rig_batch");
  fs::create_directories(dir / "in");
  write_mixamo_walk(dir / "in", 40);  // walk_mixamo.bvh
  write_joints(dir / "in" / "walk.npy", synthetic_walk(40).joint_positions(), 40);
  const Result r =
      run("denoise --in " + (dir / "in").string() + " --map " + kMixamoMap + " --out " + (dir / "out").string() + " --backend cpu");
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir / "out" / "walk.npy"));
  ASSERT_TRUE(fs::exists(dir / "out" / "walk_mixamo.bvh"));
  const bvh::File back = bvh::read((dir / "out" / "walk_mixamo.bvh").string()), src = bvh::read((dir / "in" / "walk_mixamo.bvh").string());
  ASSERT_EQ(back.joints.size(), src.joints.size());
  EXPECT_EQ(back.joints[0].name, "mixamorig:Hips");
}
