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

std::string StageReport::stopped() const {
  // A rise of up to 1 % over the last tenth is Adam's step noise at the end of a budget, not a trend.
  if (last_relative_change < -0.01 || energy_end > energy_start) return "energy rising";
  if (converged) return "settled";
  return "iteration cap";
}

nlohmann::json stages_json(const std::vector<StageReport>& stages) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& st : stages) {
    out.push_back({{"name", st.name},
                   {"iterations", st.iterations},
                   {"energy_start", st.energy_start},
                   {"energy_end", st.energy_end},
                   {"last_relative_change", st.last_relative_change},
                   {"stopped", st.stopped()}});
  }
  return out;
}

nlohmann::json stages_summary(const std::vector<StageReport>& stages) {
  nlohmann::json cap = nlohmann::json::array(), attention = nlohmann::json::array();
  for (const auto& st : stages) {
    const std::string s = st.stopped();
    if (s == "iteration cap") cap.push_back(st.name);
    if (s == "energy rising") attention.push_back(st.name);
  }
  return {{"stages_at_cap", cap}, {"attention", attention}};
}

}  // namespace nrmf::tto
