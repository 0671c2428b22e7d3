// A task's report folder (task_report.hpp): the numbers first, then the pages and plots they link.
#include "host/tto/task_report.hpp"

#include <cstdio>
#include <filesystem>

#include "host/io/text_file.hpp"
#include "host/model/backend.hpp"
#include "host/model/scoring.hpp"
#include "host/report/motion_metrics.hpp"
#include "host/report/plots.hpp"
#include "kernels/error.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf::tto {

namespace {

double mean(const std::vector<float>& v) {
  double s = 0;
  for (float x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

std::string number(const nlohmann::json& v) {
  if (v.is_number_float()) {
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", v.get<double>());
    return b;
  }
  if (v.is_string()) return report::escape(v.get<std::string>());
  return report::escape(v.dump());
}

std::string row(const std::string& name, const std::string& value) {
  return "<tr><th>" + report::escape(name) + "</th><td>" + value + "</td></tr>\n";
}

}  // namespace

void create_report_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("cannot create report folder '" + dir + "': " + ec.message());
}

report::Track motion_track(const std::string& name, const std::string& color, const Motion& m) {
  report::Track t{name, color, std::vector<Eigen::Vector3d>(m.local.size()), std::vector<Quatd>(m.local.size())};
  forward_kinematics(m.skeleton, m.frames, m.root.data(), m.local.data(), t.joints.data(), t.rotations.data());
  return t;
}

nlohmann::json truth_scores(const std::vector<Eigen::Vector3d>& input, const std::vector<Eigen::Vector3d>& result,
                            const std::vector<Eigen::Vector3d>& truth, int frames) {
  const int J = kCanonicalJoints;
  if (truth.size() != result.size() || input.size() != result.size())
    throw Error("--truth: " + std::to_string(truth.size() / J) + " frames of truth against " + std::to_string(frames) +
                " frames of result");
  return {{"input_mpjpe_mm", report::mpjpe_mm(input, truth)},
          {"result_mpjpe_mm", report::mpjpe_mm(result, truth)},
          {"input_acc_error", report::acc_error(input, truth, frames, J)},
          {"result_acc_error", report::acc_error(result, truth, frames, J)}};
}

nlohmann::json write_task_report(const std::string& dir, const TaskReport& r, const Model& model) {
  const int J = kCanonicalJoints, T = r.result.frames;
  const std::vector<Eigen::Vector3d>& input = r.tracks.front().joints;
  const std::vector<Eigen::Vector3d>& result = r.tracks.back().joints;
  // Everything is computed before the folder is made, so a bad truth leaves no report behind.
  nlohmann::json numbers = {{"task", r.title}, {"frames", T}, {"mean_change_mm", report::mpjpe_mm(input, result)}};
  const FrameScores fr = score_motion(model, cpu_field_set(model), r.result);
  numbers["result_fields_mean"] = {{"pose", mean(fr.pose)}, {"velocity", mean(fr.velocity)}, {"acceleration", mean(fr.acceleration)}};
  if (!r.truth.empty()) numbers["truth"] = truth_scores(input, result, r.truth, T);
  numbers["metrics"] = r.metrics;

  std::vector<report::Track> tracks = r.tracks;
  if (result.size() == size_t(T) * J) tracks.back().rotations = motion_track("", "", r.result).rotations;
  if (!r.truth.empty()) tracks.insert(tracks.end() - 1, report::Track{"truth", "#59a14f", r.truth});
  report::Scene scene =
      report::body_scene(canonical_body(), "nrmf " + r.title,
                         "nrmf " + r.title + ": the input beside the result" + (r.truth.empty() ? "." : " and the truth."), tracks);
  scene.side_by_side = true;
  scene.marks = r.marks;
  if (r.camera) scene.has_camera = true, scene.camera = report::camera_view(*r.camera, r.keypoints);
  if (r.scene) scene.surface = scene_surface_points(*r.scene);

  create_report_dir(dir);
  io::write_file_atomic(dir + "/view.html", report::viewer_html(scene));
  io::write_file_atomic(
      dir + "/change.svg",
      report::line_plot(r.title + ": how far each frame moved", "frame", "mm",
                        {{"mean joint distance, input to result", "#4e79a7", report::frame_errors_mm(input, result, J)}}));
  io::write_file_atomic(dir + "/fields.svg",
                        report::line_plot(r.title + ": field values of the result", "frame", "f",
                                          {{"pose", "#4e79a7", {fr.pose.begin(), fr.pose.end()}},
                                           {"velocity", "#f28e2b", {fr.velocity.begin(), fr.velocity.end()}},
                                           {"acceleration", "#59a14f", {fr.acceleration.begin(), fr.acceleration.end()}}}));
  if (!r.truth.empty())
    io::write_file_atomic(dir + "/error.svg", report::line_plot(r.title + ": error against the truth", "frame", "mm",
                                                                {{"input", "#e15759", report::frame_errors_mm(input, r.truth, J)},
                                                                 {"result", "#4e79a7", report::frame_errors_mm(result, r.truth, J)}}));
  io::write_file_atomic(dir + "/report.json", numbers.dump(2) + "\n");

  std::string html = "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>nrmf " + report::escape(r.title) +
                     "</title>\n<style>body{font-family:sans-serif;max-width:60em;margin:2em auto}table{border-collapse:collapse}"
                     "th,td{border:1px solid #ccc;padding:.2em .6em;text-align:left}img{max-width:100%}</style></head><body>\n";
  html += "<h1>nrmf " + report::escape(r.title) + "</h1>\n";
  if (!r.command.empty()) html += "<p><code>" + report::escape(r.command) + "</code></p>\n";
  html += "<p><a href=\"view.html\">Viewer: the input beside the result" + std::string(r.truth.empty() ? "" : " and the truth") +
          "</a> &middot; <a href=\"report.json\">report.json</a></p>\n<table>\n";
  html += row("frames", std::to_string(T));
  html += row("mean joint change, input to result (mm)", number(numbers["mean_change_mm"]));
  if (!r.truth.empty()) {
    const auto& t = numbers["truth"];
    html += row("MPJPE against the truth (mm): input / result", number(t["input_mpjpe_mm"]) + " / " + number(t["result_mpjpe_mm"]));
    html += row("acceleration error (m/s²): input / result", number(t["input_acc_error"]) + " / " + number(t["result_acc_error"]));
  }
  for (const char* f : {"pose", "velocity", "acceleration"})
    html += row(std::string("mean ") + f + " field of the result", number(numbers["result_fields_mean"][f]));
  if (r.metrics.contains("timings_s"))
    for (const auto& [k, v] : r.metrics["timings_s"].items()) html += row("time: " + k + " (s)", number(v));
  html += "</table>\n";
  if (r.metrics.contains("stages") && !r.metrics["stages"].empty()) {
    html += "<h2>Stages</h2>\n<table><tr><th>stage</th><th>iterations</th><th>energy</th><th>how it stopped</th></tr>\n";
    for (const auto& s : r.metrics["stages"])
      html += "<tr><td>" + number(s["name"]) + "</td><td>" + number(s["iterations"]) + "</td><td>" + number(s["energy_start"]) + " → " +
              number(s["energy_end"]) + "</td><td>" + number(s["stopped"]) + "</td></tr>\n";
    html += "</table>\n";
  }
  html += "<h2>Plots</h2>\n<p><img src=\"change.svg\" alt=\"change\"></p>\n<p><img src=\"fields.svg\" alt=\"fields\"></p>\n";
  if (!r.truth.empty()) html += "<p><img src=\"error.svg\" alt=\"error\"></p>\n";
  html += "</body></html>\n";
  io::write_file_atomic(dir + "/index.html", html);
  return numbers;
}

nlohmann::json report_or_score(const std::string& dir, const TaskReport& r, const Model& model) {
  if (!dir.empty()) {
    const nlohmann::json numbers = write_task_report(dir, r, model);
    return numbers.contains("truth") ? numbers["truth"] : nlohmann::json();
  }
  if (r.truth.empty()) return nullptr;
  return truth_scores(r.tracks.front().joints, r.tracks.back().joints, r.truth, r.result.frames);
}

}  // namespace nrmf::tto
