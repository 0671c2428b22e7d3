#!/usr/bin/env bash
# The CPU test suite under AddressSanitizer + UndefinedBehaviorSanitizer (docs/robustness.md):
# readers, SO(3), FK, MLP, projection, tasks and the CLI. Any report fails the run.
# Usage: scripts/sanitize.sh            (build-asan/, gcc; -O1 with line tables keeps the build short)
set -euo pipefail
cd "$(dirname "$0")/.."
[ -f build-asan/CMakeCache.txt ] || cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="-O1 -g1" \
  -DNRMF_SANITIZE=ON -DNRMF_BUILD_BENCH=OFF -DNRMF_BUILD_EXPERIMENTS=OFF -DNRMF_BUILD_PYTHON=OFF -DNRMF_WITH_MPI=OFF
cmake --build build-asan -j"$(nproc)" --target nrmf test_kernels test_host
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:check_initialization_order=1"
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# The long end-to-end task runs (minutes under ASan; the benchmark's, the rig round trips', the
# unit and frame-rate conversions' and the window denoiser's fills too: each 10-70 s there), the
# trainings (the trajectory field's and the Langevin test's too), the slow label and three finite-difference gradient checks
# (a minute under ASan; other tests run the same energies) stay in the normal suite; every reader, the
# hostile-input table, SO(3), FK, MLP, projection, TTO energies and interruption stay here. The
# Python module is not built here (an ASan extension needs the runtime preloaded into python3), nor
# MPI (its runtime's allocations are not ours to check).
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" -L cpu -LE slow \
  -E '^(Python\.|Mpi\.|TrajectoryField\.Learns|Langevin\.|Cli\.(Fit2d|Denoise|Inbetween|Demo|Generate|Trains)|Trainer\.|Interrupt\.KilledTraining|Determinism\.|Viewer\.Draws|Readme\.|TtoEnergies\.(PositionTermsShareOnePass|FootContactAndPenetrationGradients)|FibreProjection\.PriorJacobianMatchesFiniteDifferences|AmassBenchmark\.NoisyRow|Lafan1Benchmark\.Baselines|ThreedpwBenchmark\.InitialEstimate|UserEdges\.(JointsAtSixtyFps|BackendFromTheEnvironment)|InputFrameCli\.|ScoreFill\.|BodyScale\.Denoising|RigCli\.)'

