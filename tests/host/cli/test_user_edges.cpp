// The smaller breaks a new user met (issue 41): a --report path checked before any work, generate
// drawing its seed when none is given (and saying it), NRMF_BACKEND, --quiet, and --fps for joints.
#include <gtest/gtest.h>

#include "cli_support.hpp"
#include "host/import/resample.hpp"
#include "host/io/bvh.hpp"
#include "host/io/npy.hpp"
#include "host/motion/motion_formats.hpp"
#include "host/motion/synthetic.hpp"
#include "test_support.hpp"

using namespace nrmf;
using namespace nrmf::test;
namespace fs = std::filesystem;

TEST(UserEdges, AReportOntoAFileFailsBeforeTheOutputIsWritten) {
  const fs::path dir = scratch("edges_report");
  npy::write(positions_array(synthetic_walk(30)), (dir / "w.npy").string());
  write_text(dir / "taken", "a file");
  const Result r = run("denoise --in " + (dir / "w.npy").string() + " --out " + (dir / "d.npy").string() + " --report " +
                       (dir / "taken").string() + " --backend cpu");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("is not a folder"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "d.npy")) << "the main output was written before the report failed";
}

TEST(UserEdges, GenerateDrawsItsSeedUnlessGivenAndSaysWhichRepeatsIt) {
  const fs::path dir = scratch("edges_seed");
  const std::string base = "generate --backend cpu --frames 12 --out ";
  const Result a = run(base + (dir / "a.npy").string()), b = run(base + (dir / "b.npy").string());
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_NE(io::read_file((dir / "a.npy").string()), io::read_file((dir / "b.npy").string())) << "two runs without --seed repeat";
  const size_t at = a.err.find("pass --seed ");
  ASSERT_NE(at, std::string::npos) << a.err;
  const std::string seed = a.err.substr(at + 12, a.err.find(' ', at + 12) - at - 12);
  EXPECT_EQ(std::count(a.err.begin(), a.err.end(), '\n'), 1) << "the seed is said on the summary line: " << a.err;
  const Result again = run(base + (dir / "c.npy").string() + " --seed " + seed);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(io::read_file((dir / "a.npy").string()), io::read_file((dir / "c.npy").string())) << "the printed seed repeats the run";
  EXPECT_EQ(again.err.find("pass --seed"), std::string::npos) << "a given seed needs no word";
}

TEST(UserEdges, BackendFromTheEnvironmentAndQuietRuns) {
  const fs::path dir = scratch("edges_backend");
  npy::write(positions_array(synthetic_walk(30)), (dir / "w.npy").string());
  const std::string args = "denoise --in " + (dir / "w.npy").string() + " --out " + (dir / "d.npy").string();
  const Result env = run(args, "NRMF_BACKEND=cpu ");
  ASSERT_EQ(env.code, 0) << env.err;
  EXPECT_EQ(env.err.find("notice"), std::string::npos) << "NRMF_BACKEND=cpu asks for no probe: " << env.err;
  const Result bad = run(args, "NRMF_BACKEND=metal ");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("NRMF_BACKEND must be auto, cpu or vulkan"), std::string::npos) << bad.err;
  const Result quiet = run(args + " --quiet");
  ASSERT_EQ(quiet.code, 0) << quiet.err;
  EXPECT_EQ(quiet.err.find("notice"), std::string::npos) << quiet.err;
  EXPECT_EQ(std::count(quiet.err.begin(), quiet.err.end(), '\n'), 1) << "only the summary line: " << quiet.err;
}

TEST(UserEdges, JointsAtSixtyFpsAreDenoisedAndWrittenBackAtSixty) {
  const fs::path dir = scratch("edges_fps");
  const Motion m = synthetic_walk(61);
  const std::vector<Eigen::Vector3d> at30 = m.joint_positions();
  std::vector<Eigen::Vector3d> at60 = at30;
  std::vector<double> none;
  const int n60 = resample_joints(at60, none, 61, kCanonicalJoints, 30, 60);
  npy::write(positions_array(at60, n60), (dir / "w60.npy").string(), true);
  npy::write(positions_array(at30, 61), (dir / "w30.npy").string(), true);
  const Result r = run("denoise --in " + (dir / "w60.npy").string() + " --fps 60 --out " + (dir / "d60.npy").string() + " --bvh " +
                       (dir / "d60.bvh").string() + " --backend cpu");
  ASSERT_EQ(r.code, 0) << r.err;
  const npy::Array out = npy::read((dir / "d60.npy").string());
  ASSERT_EQ(out.shape, (std::vector<long>{n60, kCanonicalJoints, 3})) << "the joints come back at the input's rate and length";
  // The fit ran at 30 fps: the canonical BVH has the 30 fps frames, and the 60 fps joints follow
  // the clean walk as closely as a 30 fps run's do.
  EXPECT_EQ(bvh::read((dir / "d60.bvh").string()).frames, 61);
  ASSERT_EQ(run("denoise --in " + (dir / "w30.npy").string() + " --out " + (dir / "d30.npy").string() + " --backend cpu").code, 0);
  const npy::Array out30 = npy::read((dir / "d30.npy").string());
  double e60 = 0, e30 = 0;
  for (int k = 0; k < n60; ++k)
    for (int j = 0; j < kCanonicalJoints; ++j)
      for (int c = 0; c < 3; ++c)
        e60 += std::abs(out.data[size_t((k * kCanonicalJoints + j) * 3 + c)] - at60[size_t(k * kCanonicalJoints + j)][c]);
  for (size_t i = 0; i < out30.data.size(); ++i) e30 += std::abs(out30.data[i] - at30[i / 3][int(i % 3)]);
  EXPECT_LT(e60 / double(n60), 1.5 * e30 / 61.0 + 1e-3);
  EXPECT_EQ(run("denoise --in " + (dir / "w60.npy").string() + " --fps 0 --out " + (dir / "x.npy").string()).code, 2);
}

TEST(UserEdges, KeypointsAtSixtyFpsAreFittedAndWrittenBackAtSixty) {
  const fs::path dir = scratch("edges_fps2d");
  const Motion m = synthetic_walk(45);
  std::vector<Eigen::Vector3d> at60 = m.joint_positions();
  std::vector<double> none;
  const int n60 = resample_joints(at60, none, 45, kCanonicalJoints, 30, 60);
  // A camera 6 m away looking down -Z at the walk (x_c = R X + t).
  write_text(dir / "cam.json", R"({"fx": 1000, "fy": 1000, "cx": 500, "cy": 500, "width": 1000, "height": 1000,
                                   "R": [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "t": [0, 1, 6]})");
  npy::Array kp;
  kp.shape = {n60, kCanonicalJoints, 3};
  for (const auto& X : at60) {
    const Eigen::Vector3d c(X.x(), -X.y() + 1, -X.z() + 6);
    kp.data.insert(kp.data.end(), {1000 * c.x() / c.z() + 500, 1000 * c.y() / c.z() + 500, 1.0});
  }
  npy::write(kp, (dir / "kp60.npy").string());
  const Result r = run("fit2d --keypoints " + (dir / "kp60.npy").string() + " --camera " + (dir / "cam.json").string() +
                       " --fps 60 --out " + (dir / "o.npy").string() + " --backend cpu");
  ASSERT_EQ(r.code, 0) << r.err;
  const npy::Array out = npy::read((dir / "o.npy").string());
  ASSERT_EQ(out.shape, (std::vector<long>{n60, kCanonicalJoints, 3}));
  double err = 0;
  for (int i = 0; i < n60 * kCanonicalJoints; ++i)
    err += (Eigen::Vector3d(out.data[size_t(3 * i)], out.data[size_t(3 * i + 1)], out.data[size_t(3 * i + 2)]) - at60[size_t(i)]).norm();
  EXPECT_LT(err / (n60 * kCanonicalJoints), 0.3) << "the fit at the keypoints' rate is near the walk";
}
