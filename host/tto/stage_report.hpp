// What one optimisation stage did (docs/robustness.md, numerical hygiene): energies, iterations and
// whether it converged, reported as a value (Ceres-style) in --metrics-out rather than thrown.
#pragma once

#include <algorithm>
#include <cmath>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "kernels/error.hpp"

namespace nrmf::tto {

struct StageReport {
  std::string name;
  int iterations = 0;
  double energy_start = NAN, energy_end = NAN;
  // Relative energy decrease over the last tenth of the iterations (at least 5).
  double last_relative_change = NAN;
  bool converged = false;
  std::vector<double> trace = {};  // energy per iteration

  // Records the energy of an iteration; a non-finite energy is a divergence, reported at once.
  void record(double e) {
    if (!std::isfinite(e))
      throw Error(name + ": the optimisation diverged at iteration " + std::to_string(trace.size()) + " (energy is not finite)");
    trace.push_back(e);
  }
  // Converged: the energy changed by less than `tolerance` (relative) over the last tenth.
  void finish(double tolerance = 1e-3) {
    iterations = int(trace.size());
    if (trace.empty()) return;
    energy_start = trace.front();
    energy_end = trace.back();
    const size_t k = std::min(trace.size() - 1, std::max<size_t>(5, trace.size() / 10));
    const double before = trace[trace.size() - 1 - k];
    last_relative_change = (before - energy_end) / std::max(std::abs(before), 1e-12);
    converged = std::abs(last_relative_change) <= tolerance;
  }
};

// The stages as the metrics' "stages" array (name, iterations, energies, convergence), which the
// CLI's --metrics-out and the Python module's metrics dict share.
nlohmann::json stages_json(const std::vector<StageReport>& stages);
bool all_converged(const std::vector<StageReport>& stages);

}  // namespace nrmf::tto
