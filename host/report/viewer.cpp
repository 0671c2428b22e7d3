// The offline viewer page (host/report/viewer.hpp): JSON data inline, canvas 2-D perspective view.
#include "host/report/viewer.hpp"

#include <algorithm>
#include <cstdio>

#include "host/report/plots.hpp"
#include "host/report/viewer_script.hpp"
#include "kernels/error.hpp"

namespace nrmf::report {

namespace {

// Millimetre precision keeps a 10-second clip with three skeletons near 0.5 MB.
std::string scene_json(const Scene& s) {
  std::string o = "{\"fps\":" + std::to_string(s.fps) + ",\"side\":" + (s.side_by_side ? "true" : "false") + ",\"parents\":[";
  for (size_t j = 0; j < s.parents.size(); ++j) {
    if (j) o += ',';
    o += std::to_string(s.parents[j]);
  }
  o += "],\"feet\":[";
  for (size_t j = 0; j < s.feet.size(); ++j) {
    if (j) o += ',';
    o += std::to_string(s.feet[j]);
  }
  o += "],\"marks\":[";
  for (size_t k = 0; k < s.marks.size(); ++k)
    o += std::string(k ? "," : "") + "[" + std::to_string(s.marks[k].first) + "," + std::to_string(s.marks[k].second) + "]";
  char b[160];
  o += "],\"surface\":[";
  for (size_t i = 0; i < s.surface.size(); ++i) {
    std::snprintf(b, sizeof b, "%s%.3f,%.3f,%.3f", i ? "," : "", s.surface[i].x(), s.surface[i].y(), s.surface[i].z());
    o += b;
  }
  o += "],\"mark_label\":\"" + escape(s.mark_label) + "\",\"tracks\":[";
  for (size_t k = 0; k < s.tracks.size(); ++k) {
    const Track& t = s.tracks[k];
    o += std::string(k ? "," : "") + "{\"name\":\"" + escape(t.name) + "\",\"color\":\"" + escape(t.color) + "\",\"p\":[";
    for (size_t i = 0; i < t.joints.size(); ++i) {
      std::snprintf(b, sizeof b, "%s%.3f,%.3f,%.3f", i ? "," : "", t.joints[i].x(), t.joints[i].y(), t.joints[i].z());
      o += b;
    }
    o += "]";
    if (!t.rotations.empty()) {
      o += ",\"q\":[";
      for (size_t i = 0; i < t.rotations.size(); ++i) {
        const Quatd& q = t.rotations[i];
        std::snprintf(b, sizeof b, "%s%.3f,%.3f,%.3f,%.3f", i ? "," : "", q.w, q.x, q.y, q.z);
        o += b;
      }
      o += "]";
    }
    o += "}";
  }
  o += "],\"camera\":";
  if (!s.has_camera) return o + "null}";
  const CameraView& c = s.camera;
  std::snprintf(b, sizeof b, "{\"fx\":%.6g,\"fy\":%.6g,\"cx\":%.6g,\"cy\":%.6g,\"w\":%d,\"h\":%d,\"R\":[", c.fx, c.fy, c.cx, c.cy, c.width,
                c.height);
  o += b;
  for (int i = 0; i < 9; ++i) {
    std::snprintf(b, sizeof b, "%s%.9g", i ? "," : "", c.R(i / 3, i % 3));
    o += b;
  }
  std::snprintf(b, sizeof b, "],\"t\":[%.9g,%.9g,%.9g],\"kp\":[", c.t.x(), c.t.y(), c.t.z());
  o += b;
  for (size_t i = 0; i < c.keypoints.size(); ++i) {
    std::snprintf(b, sizeof b, "%s%.1f", i ? "," : "", c.keypoints[i]);
    o += b;
  }
  return o + "]}}";
}

}  // namespace

const char* track_color(size_t k) {
  static const char* const kPalette[] = {"#4e79a7", "#e15759", "#59a14f", "#f28e2b", "#b07aa1", "#76b7b2", "#edc948", "#9c755f"};
  return kPalette[k % 8];
}

CameraView camera_view(const Camera& c, std::vector<double> keypoints) {
  CameraView v;
  v.fx = c.fx, v.fy = c.fy, v.cx = c.cx, v.cy = c.cy, v.width = c.width, v.height = c.height, v.R = c.R, v.t = c.t;
  v.keypoints = std::move(keypoints);
  return v;
}

Scene body_scene(const Skeleton& skeleton, std::string title, std::string note, std::vector<Track> tracks) {
  Scene s;
  s.title = std::move(title);
  s.note = std::move(note);
  s.parents = skeleton.parents;
  for (const char* foot : {"left_ankle", "right_ankle", "left_foot", "right_foot"})
    if (skeleton.index_of(foot) >= 0) s.feet.push_back(skeleton.index_of(foot));
  s.tracks = std::move(tracks);
  return s;
}

std::string viewer_html(const Scene& s) {
  if (s.tracks.empty() || s.parents.empty()) throw Error("viewer: nothing to show");
  for (const Track& t : s.tracks)
    if (t.joints.size() != s.tracks[0].joints.size() || t.joints.size() % s.parents.size() ||
        (!t.rotations.empty() && t.rotations.size() != t.joints.size()))
      throw Error("viewer: tracks must hold the same whole number of frames");
  const size_t frames = s.tracks[0].joints.size() / s.parents.size();
  if (s.has_camera && s.camera.keypoints.size() != frames * s.parents.size() * 3)
    throw Error("viewer: the camera's keypoints must hold frames x joints x 3 values");
  std::string inset, legend_note;
  if (s.has_camera) {
    const int w = 240, h = std::max(40, int(240.0 * s.camera.height / std::max(1, s.camera.width)));
    inset = "<canvas id=\"cam\" width=\"" + std::to_string(w) + "\" height=\"" + std::to_string(h) + "\"></canvas>";
    legend_note =
        " Inset: the camera's image, its 2-D keypoints (dark dots) and each skeleton projected; the camera's frustum is drawn in the "
        "scene.";
  }
  if (!s.marks.empty()) legend_note += " Red: " + escape(s.mark_label) + " frames, on the timeline and around the picture.";
  if (!s.surface.empty()) legend_note += " Brown dots: the scene's surface.";
  return "<!doctype html><html><head><meta charset=\"utf-8\"><title>" + escape(s.title) +
         "</title><style>body{font-family:sans-serif;margin:1em;background:#fff}canvas{border:1px solid #ccc;cursor:grab}"
         "#controls{margin:.5em 0}#frame{width:560px;vertical-align:middle}button{margin-right:.5em}"
         "#timeline{position:relative;display:inline-block;width:560px;vertical-align:middle}#marks{position:relative;height:6px}"
         ".band{position:absolute;top:0;height:6px;background:#e15759}#stage{position:relative;display:inline-block}"
         "#cam{position:absolute;right:8px;top:8px;background:#fff}</style></head><body><h2>" +
         escape(s.title) + "</h2><p>" + escape(s.note) +
         "</p><div id=\"legend\"></div><div id=\"stage\"><canvas id=\"view\" width=\"800\" height=\"520\"></canvas>" + inset +
         "</div><div id=\"controls\"><button id=\"play\">pause</button><button id=\"layout\">side by side</button>"
         "<button id=\"follow\">whole path</button><button id=\"axes\">bone axes</button><span id=\"timeline\"><input id=\"frame\" "
         "type=\"range\" min=\"0\" "
         "value=\"0\" style=\"width:100%\"><div id=\"marks\"></div></span> <span id=\"label\"></span></div>"
         "<p style=\"color:#666\">Drag to orbit, wheel to zoom; the view follows the subject (<i>whole path</i> frames all of it). "
         "Orange discs: foot contacts (within 5 cm of the floor, slower than 0.3 m/s)." +
         legend_note +
         "</p><pre id=\"selftest\"></pre>"
         "<script type=\"application/json\" id=\"data\">" +
         scene_json(s) + "</script><script>" + kViewerScript + "</script></body></html>\n";
}

}  // namespace nrmf::report
