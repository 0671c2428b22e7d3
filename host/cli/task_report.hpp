// `--report DIR` of the optimisation tasks (issue 7): the viewer page of input vs result and SVG
// plots of how far each frame moved and of the fields over the result.
#pragma once

#include <string>
#include <vector>

#include "host/fields/model.hpp"
#include "host/report/viewer.hpp"

namespace nrmf::cli {

// DIR/view.html (tracks[0] = the input, tracks.back() = the result), DIR/change.svg (per-frame
// mean joint distance input → result, mm) and DIR/fields.svg (the three fields over the result).
void write_task_report(const std::string& dir, const std::string& title, const std::vector<report::Track>& tracks, const Model& model,
                       const Motion& result);

}  // namespace nrmf::cli
