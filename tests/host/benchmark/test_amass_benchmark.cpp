// `nrmf benchmark denoise` on a tiny AMASS tree in the real layouts (host/benchmark/): the split
// and the layouts are found, HuMoR's exclusions hold, the noisy-input row equals a computation
// written here from the protocol, Vtx comes with a body, and bad trees exit 1 with one line.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "amass_fixture.hpp"
#include "cli_support.hpp"
#include "host/benchmark/amass_clips.hpp"
#include "host/benchmark/denoise_benchmark.hpp"
#include "host/import/import.hpp"
#include "host/motion/motion_noise.hpp"
#include "host/motion/synthetic.hpp"
#include "kernels/error.hpp"
#include "kernels/so3/so3.hpp"

using namespace nrmf;
using namespace nrmf::test;
using Eigen::Vector3d;

namespace {

AmassTree tree_in(const std::string& name) {
  const std::string walk = data_file("cmu/07_05.bvh");
  Motion a = walk.empty() ? synthetic_walk(200) : import_file(walk).motion;
  Motion b = synthetic_walk(200);
  return write_amass_tree(scratch(name), a, b);
}

}  // namespace

TEST(AmassBenchmark, FindsTheSplitsFilesInEveryLayout) {
  const AmassTree t = tree_in("amass_find");
  const auto test_files = benchmark::find_amass_files(t.root.string(), benchmark::amass_split("test"));
  ASSERT_EQ(test_files.size(), 2u);  // the shape file and CMU are not in it
  EXPECT_EQ(test_files[0].dataset, "SSM_synced");
  EXPECT_EQ(test_files[1].name, "Transitions_mocap/mazen_c3d/walk_turn_poses");
  const auto humor = benchmark::find_amass_files(t.root.string(), benchmark::amass_split("humor"));
  ASSERT_EQ(humor.size(), 3u);
  EXPECT_TRUE(benchmark::humor_excluded(humor[0]));  // HumanEva/S1/Box_1
  EXPECT_FALSE(benchmark::humor_excluded(humor[1]));
  EXPECT_EQ(benchmark::amass_split("CMU,HumanEva").size(), 2u);
  // The 120 fps release file and the HuMoR file come to 30 fps on the body's betas.
  const AmassBody body = read_amass_body(t.body.string());
  const benchmark::AmassClip release = benchmark::read_amass_clip(test_files[1], body);
  EXPECT_EQ(release.source.fps, 120);
  EXPECT_NEAR(release.motion.frames, (release.source.frames - 1) / 4 + 1, 1);
  const benchmark::AmassClip humor_clip = benchmark::read_amass_clip(test_files[0], body);
  EXPECT_EQ(humor_clip.source.fps, 30);
  EXPECT_EQ(humor_clip.motion.frames, 200);
  EXPECT_EQ(humor_clip.betas.size(), 16u);
  // The body's betas shape the skeleton: a longer thigh than the canonical one's is possible only from the model.
  EXPECT_GT((release.motion.skeleton.offsets[4] - canonical_body().offsets[4]).norm(), 1e-6);
  EXPECT_THROW(benchmark::find_amass_files(t.root.string(), {"KIT"}), Error);
  EXPECT_THROW(benchmark::find_amass_files((t.root / "nope").string(), {"KIT"}), Error);
}

TEST(AmassBenchmark, NoisyRowEqualsTheProtocolComputedHereAndVtxNeedsABody) {
  const AmassTree t = tree_in("amass_cli");
  const fs::path out = t.root.parent_path() / "out";
  const Result r =
      run("benchmark denoise --amass " + t.root.string() + " --body " + t.body.string() + " --windows 3 --seed 5 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"summary.md", "metrics.csv", "windows.csv", "config.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  const nlohmann::json config = nlohmann::json::parse(io::read_file((out / "config.json").string()));
  EXPECT_EQ(config["windows"], 3);
  EXPECT_EQ(config["clips"].size(), 2u);
  EXPECT_EQ(config["model_crc32"].get<std::string>().size(), 8u);
  EXPECT_FALSE(config["git_sha"].get<std::string>().empty());
  // The protocol from the files, without the benchmark's code: 90-frame non-overlapping windows
  // dealt round-robin over the clips in path order (SSM_synced's 200 frames give two, the release
  // file's walk one), kept in clip then start order; N(0, 4 cm) from mt19937_64(seed * 1000003 + w),
  // x, y, z per joint.
  const AmassBody body = read_amass_body(t.body.string());
  std::vector<Motion> clips;
  for (const char* rel :
       {"SSM_synced/20160330_03333/punch_kick_poses_200_frames_30_fps.npz", "Transitions_mocap/mazen_c3d/walk_turn_poses.npz"})
    clips.push_back(import_amass((t.root / rel).string(), body));
  ASSERT_GE(clips[1].frames, 90);
  const std::vector<std::pair<int, int>> windows = {{0, 0}, {0, 90}, {1, 0}};
  double noisy = 0;
  for (size_t w = 0; w < windows.size(); ++w) {
    const std::vector<Vector3d> P = clips[size_t(windows[w].first)].joint_positions();
    std::mt19937_64 rng(5 * 1000003ull + w);
    std::normal_distribution<double> g(0, 0.04);
    double sum = 0;
    for (int f = 0; f < 90; ++f)
      for (int j = 0; j < 22; ++j) {
        const Vector3d p = P[size_t(windows[w].second + f) * 22 + size_t(j)];
        const Vector3d y(p.x() + g(rng), p.y() + g(rng), p.z() + g(rng));
        sum += (y - p).norm();
      }
    noisy += 1000 * sum / (90 * 22) / double(windows.size());
  }
  const auto rows = read_csv(out / "metrics.csv");
  ASSERT_GE(rows.size(), 5u);
  EXPECT_EQ(rows[1][0], "noisy input");
  EXPECT_NEAR(std::stod(rows[1][2]), noisy, 1e-6 * noisy);
  // NRMF's row has a mesh error; the joint-only rows have none.
  EXPECT_TRUE(rows[1][3].empty());
  EXPECT_EQ(rows[3][0], "NRMF (default priors)");
  EXPECT_FALSE(rows[3][3].empty());
  EXPECT_LT(std::stod(rows[3][2]), std::stod(rows[1][2]));
  const auto per_window = read_csv(out / "windows.csv");
  EXPECT_EQ(per_window.size(), 1 + 3 * (rows.size() - 1));
  // HuMoR's protocol on its split drops HumanEva S1 Box_1 and counts 60-frame windows.
  const fs::path humor = t.root.parent_path() / "humor";
  const Result h = run("benchmark denoise --amass " + t.root.string() +
                       " --split humor --protocol humor --noise euler:5 --windows 2 --out " + humor.string());
  ASSERT_EQ(h.code, 0) << h.err;
  const nlohmann::json hc = nlohmann::json::parse(io::read_file((humor / "config.json").string()));
  EXPECT_EQ(hc["excluded"].size(), 1u);
  EXPECT_EQ(hc["window"], 60);
  EXPECT_EQ(hc["noise"], "euler:5");
}

TEST(AmassBenchmark, BadTreesAndOptionsExitOneWithOneLine) {
  const AmassTree t = tree_in("amass_bad");
  const fs::path out = t.root.parent_path() / "bad_out";
  expect_input_error("benchmark denoise --amass " + (t.root / "missing").string() + " --out " + out.string(), out);
  expect_input_error("benchmark denoise --amass " + t.root.string() + " --split KIT --out " + out.string(), out);
  expect_input_error("benchmark denoise --amass " + t.root.string() + " --noise gauss:3 --out " + out.string(), out);
  expect_input_error("benchmark denoise --amass " + t.root.string() + " --protocol rohm --out " + out.string(), out);
  // A truncated clip in the split.
  const std::string clip = (t.root / "Transitions_mocap/mazen_c3d/walk_turn_poses.npz").string();
  const std::string bytes = io::read_file(clip);
  io::write_file_atomic(clip, bytes.substr(0, bytes.size() / 3));
  expect_input_error("benchmark denoise --amass " + t.root.string() + " --out " + out.string(), out);
}

TEST(MotionNoise, EulerNoiseHasTheRequestedSpreadAndParsesStrictly) {
  std::mt19937_64 rng(1);
  const Quatd q = so3::exp_quat(Vector3d(0.3, -0.8, 0.5));
  double sum2 = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    const double a = so3::log_quat(q.conjugate() * perturb_euler_zxy(q, 5 * M_PI / 180, rng)).norm();
    sum2 += a * a;
  }
  // Three independent N(0, s) angles about (not orthogonal, but nearby) axes: mean squared angle near 3 s^2.
  const double s = 5 * M_PI / 180;
  EXPECT_NEAR(sum2 / n / (3 * s * s), 1.0, 0.25);
  EXPECT_EQ(parse_noise("joints:0.04").level, 0.04);
  EXPECT_EQ(parse_noise("euler:5").kind, NoiseSpec::Kind::Euler);
  for (const char* bad : {"joints", "joints:", "joints:x", "euler:-1", "euler:100", "joints:2", "gauss:1", "euler:5x"})
    EXPECT_THROW(parse_noise(bad), Error) << bad;
}
