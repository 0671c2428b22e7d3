// Motion matching's costs on the shipped model's library (host/priors/motion_library.hpp,
// host/tto/library_fill.hpp): reading it from the model file, building one gap shape's search
// (10 context frames, gap 30) and filling one gap. Items are library frames, windows and gaps.
// Run: build/bench_library --benchmark_out=results/bench/library.json --benchmark_out_format=json
#include <benchmark/benchmark.h>

#include "host/model/model.hpp"
#include "host/tto/library_fill.hpp"

namespace {

const std::string kModel = NRMF_SOURCE_DIR "/models/nrmf.h5";

void BM_LibraryRead(benchmark::State& state) {
  long n = 0;
  for (auto _ : state) {
    const auto lib = nrmf::MotionLibrary::in_model_file(kModel);
    n = lib->total_frames();
    benchmark::DoNotOptimize(n);
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_LibraryRead)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LibraryWindows(benchmark::State& state) {
  size_t n = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const auto lib = nrmf::MotionLibrary::in_model_file(kModel);
    lib->clips();
    state.ResumeTiming();
    n = lib->windows(10, 30).at.size();
  }
  state.SetItemsProcessed(state.iterations() * long(n));
}
BENCHMARK(BM_LibraryWindows)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LibraryFill(benchmark::State& state) {
  const auto lib = nrmf::MotionLibrary::in_model_file(kModel);
  const int T = 41;
  std::vector<Eigen::Vector3d> q(size_t(T) * 22);
  lib->decode(0, 0, T, q.data());
  lib->windows(10, 30);
  for (auto _ : state) benchmark::DoNotOptimize(nrmf::tto::library_fill(*lib, q, T, 10, 40, {}).positions.data());
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_LibraryFill)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
