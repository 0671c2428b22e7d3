// The demo report's index.html: results per task with links to the viewer pages, the
// plots inline and the files, from the demo's metrics.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace nrmf::report {

std::string demo_page(const nlohmann::json& metrics);

}  // namespace nrmf::report
