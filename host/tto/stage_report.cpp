// Recording a stage's energies and the stage reports as metrics (stage_report.hpp).
#include "host/tto/stage_report.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "kernels/error.hpp"

namespace nrmf::tto {

void StageReport::record(double e) {
  if (!std::isfinite(e))
    throw Error(name + ": the optimisation diverged at iteration " + std::to_string(trace.size()) + " (energy is not finite)");
  trace.push_back(e);
}

void StageReport::finish(double tolerance) {
  iterations = int(trace.size());
  if (trace.empty()) return;
  energy_start = trace.front();
  energy_end = trace.back();
  const size_t k = std::min(trace.size() - 1, std::max<size_t>(5, trace.size() / 10));
  const double before = trace[trace.size() - 1 - k];
  last_relative_change = (before - energy_end) / std::max(std::abs(before), 1e-12);
  converged = std::abs(last_relative_change) <= tolerance;
}

nlohmann::json stages_json(const std::vector<StageReport>& stages) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& st : stages) {
    out.push_back({{"name", st.name},
                   {"iterations", st.iterations},
                   {"energy_start", st.energy_start},
                   {"energy_end", st.energy_end},
                   {"last_relative_change", st.last_relative_change},
                   {"converged", st.converged}});
  }
  return out;
}

bool all_converged(const std::vector<StageReport>& stages) {
  return std::all_of(stages.begin(), stages.end(), [](const auto& s) { return s.converged; });
}

}  // namespace nrmf::tto
