// PROX-format scene grids: trilinear lookup against analytic SDFs and finite
// differences, PROX's index order and corner placement, the border, and bad files refused.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <random>

#include "host/io/npy.hpp"
#include "host/io/scene_sdf.hpp"
#include "kernels/error.hpp"
#include "test_support.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

double sphere(const Vector3d& p) { return (p - Vector3d(0.1, 0.2, -0.1)).norm() - 0.5; }

}  // namespace

TEST(SceneSdf, TrilinearLookupFollowsAnAnalyticSdf) {
  const SceneSdf s = sample_sdf(sphere, Vector3d(-1, -1, -1), Vector3d(1, 1.2, 1), 81);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  const double h = 2.0 / 80;
  for (int n = 0; n < 200; ++n) {
    const Vector3d p(u(rng), u(rng), u(rng));
    Vector3d g;
    const double d = s.distance(p, &g);
    // Interpolation error of a smooth function: a fraction of a cell squared over the curvature
    // radius (the SDF has a kink at the centre).
    if ((p - Vector3d(0.1, 0.2, -0.1)).norm() > 0.1) {
      EXPECT_NEAR(d, sphere(p), h * h) << p.transpose();
    }
    if ((p - Vector3d(0.1, 0.2, -0.1)).norm() > 0.2) {
      EXPECT_LT((g - (p - Vector3d(0.1, 0.2, -0.1)).normalized()).norm(), 0.05);
    }
    // The gradient is the interpolant's own derivative.
    for (int a = 0; a < 3; ++a) {
      const double e = 1e-7;
      const double fd = (s.distance(p + e * Vector3d::Unit(a)) - s.distance(p - e * Vector3d::Unit(a))) / (2 * e);
      EXPECT_NEAR(g[a], fd, 1e-5);
    }
  }
}

TEST(SceneSdf, LinearFieldsAreExactAndCornersSitOnMinAndMax) {
  // A linear function is reproduced exactly, so the value pins down where samples sit.
  auto lin = [](const Vector3d& p) { return 0.3 * p.x() - 0.7 * p.y() + 0.2 * p.z() + 0.05; };
  const SceneSdf s = sample_sdf(lin, Vector3d(-2, 0, 1), Vector3d(2, 3, 2), 9);
  Vector3d g;
  EXPECT_NEAR(s.distance(Vector3d(0.33, 1.7, 1.21), &g), lin(Vector3d(0.33, 1.7, 1.21)), 1e-6);
  EXPECT_NEAR((g - Vector3d(0.3, -0.7, 0.2)).norm(), 0, 1e-5);
  // Sample (i, j, k) at min + (i, j, k) (max - min) / (D - 1), first index along x.
  EXPECT_FLOAT_EQ(s.values[(size_t(8) * 9 + 0) * 9 + 0], float(lin(Vector3d(2, 0, 1))));
  EXPECT_FLOAT_EQ(s.values[(size_t(0) * 9 + 0) * 9 + 8], float(lin(Vector3d(-2, 0, 2))));
  // Outside, the border's value, and no gradient along the clamped axis.
  EXPECT_NEAR(s.distance(Vector3d(5, 1, 1.5), &g), lin(Vector3d(2, 1, 1.5)), 1e-6);
  EXPECT_EQ(g.x(), 0.0);
  EXPECT_NEAR(g.y(), -0.7, 1e-5);
}

TEST(SceneSdf, ReadsWhatItWritesFlatOrCubed) {
  const auto dir = test::scratch("scene_sdf");
  const SceneSdf s = sample_sdf(sphere, Vector3d(-1, -1, -1), Vector3d(1, 1, 1), 17);
  write_scene(s, (dir / "room.json").string());
  EXPECT_TRUE(std::filesystem::exists(dir / "room_sdf.npy"));
  const SceneSdf r = read_scene((dir / "room.json").string());
  EXPECT_EQ(r.dim, 17);
  EXPECT_EQ(r.values, s.values);
  EXPECT_EQ(r.min, s.min);
  // PROX's own files hold the grid flat.
  npy::Array flat;
  flat.shape = {17 * 17 * 17};
  flat.data.assign(s.values.begin(), s.values.end());
  npy::write(flat, (dir / "room_sdf.npy").string());
  EXPECT_EQ(read_scene((dir / "room.json").string()).values, s.values);
}

TEST(SceneSdf, BadScenesAreOneLineErrors) {
  const auto dir = test::scratch("scene_sdf_bad");
  const std::string json = (dir / "s.json").string();
  auto write_json = [&](const std::string& text) { std::ofstream(json) << text; };
  auto message = [&]() {
    try {
      read_scene(json);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  write_json(R"({"min": [0, 0, 0], "max": [1, 1, 1], "dim": 4})");
  EXPECT_NE(message().find("s_sdf.npy"), std::string::npos) << message();  // the grid is missing
  npy::Array a;
  a.shape = {4, 4, 5};
  a.data.assign(80, 1.0);
  npy::write(a, (dir / "s_sdf.npy").string());
  EXPECT_NE(message().find("expected shape (64,) or (4,4,4), found (4,4,5)"), std::string::npos) << message();
  a.shape = {4, 4, 4};
  a.data.assign(64, 1.0);
  {
    // npy::write refuses NaN: patch one float64 of the written bytes.
    std::string bytes = npy::format(a, true);
    const double nan = NAN;
    std::memcpy(&bytes[bytes.size() - (64 - 7) * 8], &nan, 8);
    std::ofstream(dir / "s_sdf.npy", std::ios::binary) << bytes;
  }
  EXPECT_NE(message().find("is NaN"), std::string::npos) << message();
  write_json(R"({"min": [0, 0, 0], "max": [1, 0, 1], "dim": 4})");
  npy::write(a, (dir / "s_sdf.npy").string());
  EXPECT_NE(message().find("max must exceed min"), std::string::npos) << message();
  write_json(R"({"min": [0, 0], "max": [1, 1, 1], "dim": 4})");
  EXPECT_NE(message().find("'min' must be an array of 3 numbers"), std::string::npos) << message();
  write_json(R"({"min": [0, 0, 0], "max": [1, 1, 1], "dim": 1})");
  EXPECT_NE(message().find("'dim' must lie in [2, 2048]"), std::string::npos) << message();
  write_json("{ not json");
  EXPECT_NE(message().find("not valid JSON"), std::string::npos) << message();
}

TEST(SceneSdf, SurfacePointsLieOnTheZeroLevel) {
  const SceneSdf s = sample_sdf(sphere, Vector3d(-1, -1, -1), Vector3d(1, 1, 1), 41);
  const auto all = scene_surface_points(s, 1000000);
  ASSERT_GT(all.size(), 1000u);
  for (const auto& p : all) EXPECT_NEAR(sphere(p), 0.0, 0.01) << p.transpose();
  EXPECT_EQ(scene_surface_points(s, 300).size(), 300u);
  const SceneSdf empty = sample_sdf([](const Vector3d&) { return 1.0; }, Vector3d(-1, -1, -1), Vector3d(1, 1, 1), 8);
  EXPECT_TRUE(scene_surface_points(empty).empty());
}
