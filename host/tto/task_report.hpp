// `--report DIR` of the optimisation tasks (CLI and Python alike): index.html with the run's
// numbers and links, the viewer page of input beside result (and the truth when given), SVG plots.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "host/io/scene_sdf.hpp"
#include "host/model/model.hpp"
#include "host/report/viewer.hpp"

namespace nrmf::tto {

// Creates a report folder (and its parents), or throws saying why it cannot.
void create_report_dir(const std::string& dir);

// A viewer track of a motion: its joints and, for the bone axes, its global rotations.
report::Track motion_track(const std::string& name, const std::string& color, const Motion& m);

struct TaskReport {
  std::string title;                  // the task: "denoise", "inbetween", "fit2d"
  std::string command;                // how it was run, shown on the index page
  std::vector<report::Track> tracks;  // tracks[0] = the input, tracks.back() = the result
  Motion result;
  nlohmann::json metrics;                   // the run's --metrics-out values, shown as numbers
  std::vector<Eigen::Vector3d> truth = {};  // frames x 22 ground truth to score against (--truth), or empty
  std::vector<std::pair<int, int>> marks = {};
  const Camera* camera = nullptr;
  std::vector<double> keypoints = {};  // with camera: frames x 22 x 3
  const SceneSdf* scene = nullptr;     // --scene: its surface is drawn
};

// The scores of input and result against the truth (MPJPE mm, acceleration error m/s^2, per-frame
// errors), as report.json and the index page show them.
nlohmann::json truth_scores(const std::vector<Eigen::Vector3d>& input, const std::vector<Eigen::Vector3d>& result,
                            const std::vector<Eigen::Vector3d>& truth, int frames);

// DIR/index.html (numbers, stages, links), DIR/report.json (the same numbers), DIR/view.html,
// DIR/change.svg (how far each frame moved), DIR/fields.svg (the fields over input and result)
// and, with a truth, DIR/error.svg (per-frame error of input and result). Returns the numbers.
nlohmann::json write_task_report(const std::string& dir, const TaskReport& r, const Model& model);
// After a task (CLI and Python alike): the report folder when `dir` is set, and the scores against
// r.truth when there is one (null otherwise).
nlohmann::json report_or_score(const std::string& dir, const TaskReport& r, const Model& model);

}  // namespace nrmf::tto
