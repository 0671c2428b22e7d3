// `nrmf benchmark fit2d` on a tiny 3DPW tree in the real layout (protocol-2 pickles): the initial
// estimate's row equals VIBE's metrics computed here from the fixture's own arrays, NRMF improves
// on it, the pickle reader refuses a pickle that would run code, and bad trees exit 1.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "cli_support.hpp"
#include "host/import/import.hpp"
#include "host/motion/synthetic.hpp"
#include "threedpw_fixture.hpp"

using namespace nrmf;
using namespace nrmf::test;
using Eigen::Vector3d;

namespace {

ThreedpwTree tree_in(const std::string& name) {
  const std::string walk = data_file("cmu/07_05.bvh");
  const Motion a = walk.empty() ? synthetic_walk(200) : import_file(walk).motion;
  return write_threedpw_tree(scratch(name), a, synthetic_walk(200));
}

// Mean distance after the similarity transform that best maps a onto b (Umeyama, with scale).
double procrustes(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  const Vector3d ma = a.rowwise().mean(), mb = b.rowwise().mean();
  const Eigen::Matrix3Xd A = a.colwise() - ma, B = b.colwise() - mb;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(B * A.transpose(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  const Eigen::Matrix3d R = svd.matrixU() * D * svd.matrixV().transpose();
  const double s = (svd.singularValues().asDiagonal() * D).trace() / A.squaredNorm();
  return ((s * R * A).colwise() + mb - b).colwise().norm().mean();
}

std::string cache_prefix(const fs::path& dir) { return "XDG_CACHE_HOME='" + (dir / "cache").string() + "' "; }

}  // namespace

TEST(ThreedpwBenchmark, InitialEstimateRowEqualsVibesMetricsComputedHere) {
  const ThreedpwTree t = tree_in("threedpw_cli");
  const fs::path out = t.root.parent_path() / "out";
  const Result r =
      run("benchmark fit2d --3dpw " + t.root.string() + " --body " + t.body.string() + " --windows 3 --seed 5 --out " + out.string(),
          cache_prefix(t.root.parent_path()));
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json config = nlohmann::json::parse(io::read_file((out / "config.json").string()));
  EXPECT_EQ(config["tracks"], 3);
  EXPECT_EQ(config["windows"], 3);
  EXPECT_EQ(config["sequences"].size(), 2u);

  // The protocol from the fixture's arrays: the first 90-frame window of each track (tracks by
  // sequence name, then person); frames with a camera pose and more than 6 keypoints above 0.3.
  const SmplModel body = read_smpl_model(t.body.string());
  std::map<std::string, int> index;
  for (int j = 0; j < kCanonicalJoints; ++j) index[canonical_body().names[size_t(j)]] = j;
  std::vector<int> lsp;
  for (const char* n : {"right_ankle", "right_knee", "right_hip", "left_hip", "left_knee", "left_ankle", "right_wrist", "right_elbow",
                        "right_shoulder", "left_shoulder", "left_elbow", "left_wrist", "neck", "head"})
    lsp.push_back(index.at(n));
  double mpjpe = 0, pa = 0, trans = 0, accel = 0, frames = 0, accel_frames = 0;
  const std::vector<std::pair<std::string, int>> tracks = {
      {"downtown_walking_00", 0}, {"office_phoneCall_00", 0}, {"office_phoneCall_00", 1}};
  for (size_t w = 0; w < tracks.size(); ++w) {
    const npz::Members raw = npz::read((t.raw / (tracks[w].first + ".npz")).string());
    const std::string p = std::to_string(tracks[w].second);
    const npy::Array cam = npy::parse(raw.at("cam_poses"), "c"), poses = npy::parse(raw.at("poses_" + p), "p"),
                     tr = npy::parse(raw.at("trans_" + p), "t"), betas = npy::parse(raw.at("betas_" + p), "b"),
                     kp = npy::parse(raw.at("poses2d_" + p), "k"), valid = npy::parse(raw.at("campose_valid_" + p), "v");
    const std::vector<Vector3d> G24 = smpl_truth_joints(body, poses, tr, betas.data);
    Vector3d up = Vector3d::Zero();
    std::vector<Eigen::Matrix3d> R(120);
    for (int k = 0; k < 120; ++k) {
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) R[size_t(k)](a, b) = cam.data[size_t(k * 16 + 4 * a + b)];
      up -= R[size_t(k)].row(1).transpose();
    }
    const Eigen::Matrix3d turn = Eigen::Quaterniond::FromTwoVectors(up.normalized(), Vector3d::UnitY()).toRotationMatrix();
    std::mt19937_64 rng(5 * 1000003ull + w);
    std::normal_distribution<double> jit(0, 0.05), depth(0, 0.10);
    std::vector<Eigen::Matrix3Xd> P, Q;
    std::vector<Vector3d> pp, gp;
    std::vector<bool> ok;
    for (int k = 0; k < 90; ++k) {
      const Vector3d axis = turn * R[size_t(k)].row(2).transpose();
      const double dz = depth(rng);
      std::vector<Vector3d> g(22), e(22);
      for (int j = 0; j < 22; ++j) {
        g[size_t(j)] = turn * G24[size_t(k) * 24 + size_t(j)];
        const double x = jit(rng), y = jit(rng), z = jit(rng);
        e[size_t(j)] = g[size_t(j)] + Vector3d(x, y, z) + dz * axis;
      }
      Eigen::Matrix3Xd a(3, 14), b(3, 14);
      for (int i = 0; i < 14; ++i) a.col(i) = e[size_t(lsp[size_t(i)])], b.col(i) = g[size_t(lsp[size_t(i)])];
      a = a.colwise() - Vector3d(0.5 * (a.col(2) + a.col(3)));
      b = b.colwise() - Vector3d(0.5 * (b.col(2) + b.col(3)));
      P.push_back(a), Q.push_back(b), pp.push_back(e[0]), gp.push_back(g[0]);
      int seen = 0;
      for (int i = 0; i < 18; ++i) seen += kp.data[size_t(k * 54 + 36 + i)] > 0.3;
      ok.push_back(valid.data[size_t(k)] > 0.5 && seen > 6);
    }
    for (int k = 0; k < 90; ++k) {
      if (!ok[size_t(k)]) continue;
      mpjpe += 1000 * (P[size_t(k)] - Q[size_t(k)]).colwise().norm().mean();
      pa += 1000 * procrustes(P[size_t(k)], Q[size_t(k)]);
      trans += 1000 * (pp[size_t(k)] - gp[size_t(k)]).norm();
      ++frames;
      if (k >= 1 && k + 1 < 90 && ok[size_t(k - 1)] && ok[size_t(k + 1)]) {
        const Eigen::Matrix3Xd d =
            (P[size_t(k + 1)] - 2 * P[size_t(k)] + P[size_t(k - 1)]) - (Q[size_t(k + 1)] - 2 * Q[size_t(k)] + Q[size_t(k - 1)]);
        accel += 1000 * d.colwise().norm().mean(), ++accel_frames;
      }
    }
  }
  EXPECT_EQ(frames, 3 * 90 - 2 * 5);  // the first sequence's and the second's first person lose frames 50-52 and 70-71
  const auto rows = read_csv(out / "metrics.csv");
  ASSERT_GE(rows.size(), 4u);
  ASSERT_EQ(rows[1][0].rfind("initial estimate", 0), 0u);
  EXPECT_NEAR(std::stod(rows[1][2]), mpjpe / frames, 1e-6 * mpjpe / frames);
  EXPECT_NEAR(std::stod(rows[1][3]), pa / frames, 1e-6 * pa / frames);
  EXPECT_TRUE(rows[1][4].empty());  // an estimate of joints has no mesh
  EXPECT_NEAR(std::stod(rows[1][5]), accel / accel_frames, 1e-6 * accel / accel_frames);
  EXPECT_NEAR(std::stod(rows[1][6]), trans / frames, 1e-6 * trans / frames);
  // NRMF fits the keypoints and the moving camera closer than the estimate it starts from.
  EXPECT_EQ(rows[3][0], "NRMF (fit2d's default priors)");
  EXPECT_LT(std::stod(rows[3][2]), 0.8 * std::stod(rows[1][2]));
  EXPECT_LT(std::stod(rows[3][5]), std::stod(rows[1][5]));
  EXPECT_FALSE(rows[3][4].empty());
  EXPECT_GT(std::stod(rows[3][4]), 0);
}

TEST(ThreedpwBenchmark, PicklesThatNameOtherObjectsOrLackKeysAreRefused) {
  const ThreedpwTree t = tree_in("threedpw_bad");
  const fs::path base = t.root.parent_path(), out = base / "bad_out", marker = base / "pwned";
  auto python = [&](const fs::path& dir, const std::string& code) {
    fs::create_directories(dir);
    const fs::path script = base / "write.py";
    write_text(script, "import os, pickle, sys\nDIR = sys.argv[1]\nMARKER = sys.argv[2]\n" + code);
    ASSERT_EQ(std::system(("/usr/bin/python3 '" + script.string() + "' '" + dir.string() + "' '" + marker.string() + "'").c_str()), 0);
  };
  auto refused = [&](const fs::path& dir) {
    expect_input_error("benchmark fit2d --3dpw " + dir.string() + " --body " + t.body.string() + " --out " + out.string(), out,
                       cache_prefix(base));
  };
  // A pickle that would run a shell command when unpickled by an unrestricted reader.
  python(base / "evil",
         "class E:\n    def __reduce__(self):\n        return (os.system, ('touch ' + MARKER,))\n"
         "pickle.dump({'poses': [E()]}, open(os.path.join(DIR, 'evil.pkl'), 'wb'), protocol=2)\n");
  refused(base / "evil");
  EXPECT_FALSE(fs::exists(marker)) << "the pickle's command ran";
  python(base / "keyless", "pickle.dump({'poses': []}, open(os.path.join(DIR, 'a.pkl'), 'wb'), protocol=2)\n");
  refused(base / "keyless");
  const fs::path truncated = base / "truncated";
  fs::create_directories(truncated);
  const std::string bytes = io::read_file((t.root / "sequenceFiles/test/downtown_walking_00.pkl").string());
  io::write_file_atomic((truncated / "downtown_walking_00.pkl").string(), bytes.substr(0, bytes.size() / 2));
  refused(truncated);
  refused(base / "missing");
  expect_input_error("benchmark fit2d --3dpw " + t.root.string() + " --body " + (base / "nope.bvh").string() + " --out " + out.string(),
                     out);
}
