// `nrmf bench` (issue 42, docs/performance.md): the throughput of one field network's values,
// values + input gradients and RMF-Grad projection on every backend at a list of batch sizes,
// each cell's parity against the plain CPU reference measured on the same inputs, the ratio to
// the fast CPU path, and the device's own time (timestamps) beside wall time for Vulkan.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "kernels/mlp/evaluator.hpp"
#include "kernels/mlp/field_kind.hpp"

namespace nrmf {

enum class BenchOp { Values, Gradients, Projection };
const char* bench_op_name(BenchOp op);

struct BenchBackend {
  std::string name;    // reference, eigen, cpu, vulkan:N
  std::string device;  // what runs it, with the device's type for Vulkan ("llvmpipe (cpu)")
  std::function<std::unique_ptr<mlp::FieldEvaluator>()> make;
};

struct BenchOptions {
  std::vector<int> batches = {1, 16, 256, 4096, 65536};
  std::vector<BenchOp> ops = {BenchOp::Values, BenchOp::Gradients, BenchOp::Projection};
  double min_seconds = 0.1;  // timed calls per cell until this much wall time
  // A cell whose call time, extrapolated from the same backend's smaller batches, passes this is
  // not run (and says so): the plain reference's projection at 65,536 samples takes minutes.
  double cell_budget = 2.0;
  double tolerance = 1e-4;  // parity of values and gradients: the largest relative difference allowed
  // ... and of the projection's end points, as a share of the way moved: ten float iterations
  // against double ones measure up to 9e-5 on the shipped fields (every CPU and Vulkan path here),
  // and a device's own rounding may add to it.
  double projection_tolerance = 1e-3;
  uint64_t seed = 1;
  // Which field the net is: its projection (pose or motion), or none for the trajectory field.
  bool projectable = true;
  FieldKind kind = FieldKind::Pose;
};

struct BenchCell {
  std::string backend, device;
  BenchOp op = BenchOp::Values;
  int batch = 0;
  std::string skipped;  // why the cell did not run; empty when it did
  int calls = 0;
  double wall_s = 0;      // per call
  double device_s = -1;   // per call, from timestamps (Vulkan); -1 where there are none
  double compute_s = -1;  // the dispatches' part of device_s
  double items_per_s = 0;
  double ratio_to_cpu = 0;  // items/s over the fast CPU path's at the same op and batch; 0 when it has none
  double parity = 0;        // the largest relative difference from the reference (see backend_bench.cpp)
  int parity_rows = 0;      // rows it was measured on
  bool parity_ok = true;
};

struct BenchReport {
  std::vector<BenchCell> cells;
  bool parity_ok = true;
  double seconds = 0;
};

// progress(done, total) after each cell. Cells run backend by backend, batches ascending.
BenchReport run_bench(const mlp::FieldNet& net, const std::vector<BenchBackend>& backends, const BenchOptions& o,
                      const std::function<void(int, int)>& progress = nullptr);

}  // namespace nrmf
