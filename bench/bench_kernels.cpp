// Benchmarks of the foundation kernels: batched forward kinematics and the FK Jacobian.
// Run: build/bench_kernels --benchmark_out=results/bench/kernels.json --benchmark_out_format=json
#include <benchmark/benchmark.h>

#include <random>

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

}  // namespace

BENCHMARK_MAIN();
