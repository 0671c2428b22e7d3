// The stage reports as metrics (stage_report.hpp).
#include "host/tto/stage_report.hpp"

#include <nlohmann/json.hpp>

namespace nrmf::tto {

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
