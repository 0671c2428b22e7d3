// `--report DIR` of the optimisation tasks: the viewer page of input vs result and SVG
// plots of how far each frame moved and of the fields over the result.
#pragma once

#include <string>
#include <vector>

#include "host/model/model.hpp"
#include "host/io/scene_sdf.hpp"
#include "host/report/viewer.hpp"

namespace nrmf::cli {

// Creates a report folder (and its parents), or throws saying why it cannot.
void create_report_dir(const std::string& dir);
// Before any work: a --report path that is a file, or whose parent is missing, is refused.
void require_report_dir(const std::string& dir);

// A viewer track of a motion: its joints and, for the bone axes, its global rotations.
report::Track motion_track(const std::string& name, const std::string& color, const Motion& m);

// What a task's viewer page shows beyond the skeletons: an in-between gap, fit2d's camera, a scene.
struct ReportExtras {
  std::vector<std::pair<int, int>> marks;
  const Camera* camera = nullptr;
  std::vector<double> keypoints;    // with camera: frames x 22 x 3
  const SceneSdf* scene = nullptr;  // --scene: its surface is drawn
};

// DIR/view.html (tracks[0] = the input, tracks.back() = the result), DIR/change.svg (per-frame
// mean joint distance input → result, mm) and DIR/fields.svg (the three fields over the result).
void write_task_report(const std::string& dir, const std::string& title, const std::vector<report::Track>& tracks, const Model& model,
                       const Motion& result, const ReportExtras& extras = {});

}  // namespace nrmf::cli
