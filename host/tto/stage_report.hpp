// What one optimisation stage did (docs/robustness.md, numerical hygiene): energies, iterations and
// whether it converged, reported as a value (Ceres-style) in --metrics-out rather than thrown.
#pragma once

#include <cmath>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace nrmf::tto {

struct StageReport {
  std::string name;
  int iterations = 0;
  double energy_start = NAN, energy_end = NAN;
  // Relative energy decrease over the last tenth of the iterations (at least 5).
  double last_relative_change = NAN;
  bool converged = false;
  std::vector<double> trace = {};  // energy per iteration

  // Records the energy of an iteration; a non-finite energy is a divergence, thrown at once.
  void record(double e);
  // Converged: the energy changed by less than `tolerance` (relative) over the last tenth.
  void finish(double tolerance = 1e-3);
  // How the stage stopped, for a user: "settled" (converged), "iteration cap" (its fixed budget,
  // the energy still falling: what the tasks' tuned budgets do) or "energy rising" (over its last
  // tenth, or above where it started: worth a look).
  std::string stopped() const;
};

// The stages as the metrics' "stages" array (name, iterations, energies, how each stopped), which
// the CLI's --metrics-out and the Python module's metrics dict share.
nlohmann::json stages_json(const std::vector<StageReport>& stages);
// The metrics' summary of the stages: "stages_at_cap" (names of those that used their whole
// budget) and "attention" (those whose energy rose: empty on a normal run).
nlohmann::json stages_summary(const std::vector<StageReport>& stages);

}  // namespace nrmf::tto
