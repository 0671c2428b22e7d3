// The trajectory field's energy on a motion (kernels/priors/trajectory_field.hpp): its inputs are
// the window prior's canonical coordinates, joint-major, and its gradient is the central
// difference of its value with the windows' frames held fixed.
#include <gtest/gtest.h>

#include <random>

#include "kernels/priors/trajectory_field.hpp"
#include "random_net.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

std::vector<Vector3d> wavy_positions(int T, int J, uint64_t seed) {
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::normal_distribution<double> g(0, 0.3);
  std::vector<Vector3d> base(static_cast<size_t>(J));
  for (auto& b : base) b = Vector3d(g(rng), 1 + g(rng), g(rng));
  base[1].x() += 0.2, base[2].x() -= 0.2;  // hips apart, so the heading is defined
  std::vector<Vector3d> p(size_t(T) * J);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < J; ++j)
      p[size_t(t) * J + j] = base[size_t(j)] + 0.05 * Vector3d(std::sin(0.3 * t + j), std::cos(0.2 * t * j), 0.1 * t);
  return p;
}

TrajectoryField small_field(int length) {
  TrajectoryField f;
  f.length = length;
  f.net = test::random_trajectory_net(length, 5);
  return f;
}

}  // namespace

TEST(TrajectoryField, FeaturesAreTheWindowCoordinatesJointMajor) {
  const TrajectoryField field = small_field(6);
  const int J = field.joints(), T = 20;
  const auto p = wavy_positions(T, J, 1);
  const auto windows = trajectory_windows(field, p.data(), T, 4);
  ASSERT_EQ(windows.size(), 5u);  // starts 0, 4, 8, 12 and the last full window at 14
  EXPECT_EQ(windows.back().start, T - 6);
  WindowPrior shape;
  shape.length = 6;
  for (const WindowFrame& f : windows) {
    const Eigen::VectorXf z = window_coordinates(shape, f, p.data()).cast<float>();
    std::vector<float> a(size_t(field.dimension()));
    trajectory_features(6, J, f, p.data(), a.data());
    // Feature (joint j, frame l, axis k) at j * 3 * 6 + 3 l + k is z's (frame l, joint j, axis k).
    for (int l = 0; l < 6; ++l)
      for (int j = 0; j < J; ++j)
        for (int k = 0; k < 3; ++k) EXPECT_EQ(a[size_t(j) * 18 + 3 * l + k], z[3 * (l * J + j) + k]) << l << " " << j << " " << k;
    // Joint 3's frame 2, axis y sits at 3 * 6 * 3 + 3 * 2 + 1.
    EXPECT_FLOAT_EQ(a[3 * 18 + 7], z[3 * (2 * J + 3) + 1]);
  }
}

TEST(TrajectoryField, CostGradientIsTheCentralDifference) {
  const TrajectoryField field = small_field(5);
  const int J = field.joints(), T = 11;
  auto p = wavy_positions(T, J, 2);
  const auto windows = trajectory_windows(field, p.data(), T, 2);
  auto eval = mlp::make_reference_evaluator(field.net);
  TrajectoryFieldEvaluator e(field, eval.get());
  const double w = 0.7;
  std::vector<Vector3d> g(p.size(), Vector3d::Zero());
  const double c = e.cost(windows, p.data(), w, g.data());
  ASSERT_GT(c, 0);
  ASSERT_EQ(e.distances().size(), windows.size());
  double f2 = 0;
  for (float d : e.distances()) f2 += double(d) * d;
  EXPECT_NEAR(c, 0.5 * w * field.dimension() * f2, 1e-9 * c) << "w/2 D f^2 over the windows";
  double norm = 0;
  for (const auto& v : g) norm += v.squaredNorm();
  norm = std::sqrt(norm);
  ASSERT_GT(norm, 0);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> pick(0, int(p.size()) - 1);
  const double h = 1e-3;
  for (int k = 0; k < 30; ++k) {
    const int i = pick(rng), a = k % 3;
    const double keep = p[size_t(i)][a];
    p[size_t(i)][a] = keep + h;
    const double up = e.cost(windows, p.data(), w, nullptr);
    p[size_t(i)][a] = keep - h;
    const double down = e.cost(windows, p.data(), w, nullptr);
    p[size_t(i)][a] = keep;
    EXPECT_NEAR(g[size_t(i)][a], (up - down) / (2 * h), 2e-3 * norm) << "joint position " << i << " axis " << a;
  }
  std::vector<Vector3d> none(p.size(), Vector3d::Zero());
  EXPECT_EQ(e.cost({}, p.data(), w, none.data()), 0.0);
}
