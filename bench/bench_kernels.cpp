// Benchmarks of the foundation kernels: batched forward kinematics, the FK Jacobian and the
// clip-wide rotation prior fit (fibre_prior_fit.hpp).
// Run: build/bench_kernels --benchmark_out=results/bench/kernels.json --benchmark_out_format=json
#include <benchmark/benchmark.h>

#include <random>

#include "kernels/projection/fibre_prior_fit.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"

using namespace nrmf;

namespace {

void BM_Skeleton_Fk(benchmark::State& state) {
  const Skeleton& s = canonical_body();
  const int T = int(state.range(0)), J = s.size();
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 0.5);
  std::vector<Quatd> R(size_t(T) * J);
  for (auto& q : R) q = so3::exp_quat(Eigen::Vector3d(n(rng), n(rng), n(rng)));
  std::vector<Eigen::Vector3d> root(T, Eigen::Vector3d::Zero()), P(size_t(T) * J);
  for (auto _ : state) {
    forward_kinematics(s, T, root.data(), R.data(), P.data());
    benchmark::DoNotOptimize(P.data());
  }
  state.SetItemsProcessed(state.iterations() * T);
}
BENCHMARK(BM_Skeleton_Fk)->Name("BM_Skeleton_Fk/cpu")->Arg(1)->Arg(64)->Arg(1024)->Arg(8192);

void BM_Skeleton_FkJacobian(benchmark::State& state) {
  const Skeleton& s = canonical_body();
  std::vector<Quatd> R(s.size());
  const Eigen::Vector3d root = Eigen::Vector3d::Zero();
  for (auto _ : state) benchmark::DoNotOptimize(position_jacobian(s, root, R.data()).data());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Skeleton_FkJacobian)->Name("BM_Skeleton_FkJacobian/cpu/1");

// A clip of random poses fitted to a random prior over all joints, the defaults of denoise and
// fit2d (40 steps at most, 4 rad/s at 30 fps); each iteration starts from the same rotations.
void BM_FibrePriorFit(benchmark::State& state) {
  const Skeleton& s = canonical_body();
  const int T = int(state.range(0)), J = s.size();
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 0.3);
  RotationPrior p;
  for (int j = 0; j < kCanonicalJoints; ++j) {
    p.mean[size_t(j)] = so3::exp_quat(Eigen::Vector3d(n(rng), n(rng), n(rng)));
    p.covariance[size_t(j)] = 0.02 * Eigen::Matrix3d::Identity();
  }
  const Eigen::MatrixXd L = Eigen::MatrixXd::Random(3 * kModelledJoints, 3 * kModelledJoints);
  p.joint_covariance = 0.001 * L * L.transpose() + 0.02 * Eigen::MatrixXd::Identity(L.rows(), L.cols());
  p.update_whitening();
  std::vector<Quatd> start(size_t(T) * J);
  for (auto& q : start) q = so3::exp_quat(Eigen::Vector3d(n(rng), n(rng), n(rng)));
  std::vector<Quatd> q;
  int steps = 0;
  for (auto _ : state) {
    q = start;
    steps = fit_fibre_to_prior(s, q.data(), T, p, FibrePriorFitOptions{40, 4.0 / 30}).accepted_steps;
    benchmark::DoNotOptimize(q.data());
  }
  state.counters["accepted_steps"] = steps;
  state.SetItemsProcessed(state.iterations() * T);
}
BENCHMARK(BM_FibrePriorFit)->Name("BM_FibrePriorFit/cpu")->Arg(90)->Arg(300)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
