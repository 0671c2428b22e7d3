// The offline motion viewer: one self-contained HTML file per result, its data inline
// and a few hundred lines of plain JavaScript on a canvas (no network): skeletons side by side or
// overlaid, a camera that follows the subject (or frames the whole path), a floor grid, foot
// contacts, optional bone axes (twist), marked frame ranges (an in-between gap) on the timeline and
// in the picture, and for monocular fitting the camera in the scene and an inset of its image with
// the 2-D keypoints, and a scene's surface as points.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "host/io/camera.hpp"
#include "kernels/skeleton/skeleton.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf::report {

struct Track {
  std::string name, color;              // CSS colour
  std::vector<Eigen::Vector3d> joints;  // frames x J, metres, Y up
  std::vector<Quatd> rotations = {};    // optional, frames x J global rotations: drawn as bone axes (twist)
};

// A pinhole camera (x_c = R X + t, OpenCV axes) and what it saw: frames x J x (u, v, confidence).
struct CameraView {
  double fx = 1000, fy = 1000, cx = 500, cy = 500;
  int width = 1000, height = 1000;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  std::vector<double> keypoints;
};

struct Scene {
  std::string title, note;
  double fps = 30;
  std::vector<int> parents;                // per joint, -1 for the root
  std::vector<int> feet;                   // joints that get foot-contact markers
  std::vector<Track> tracks;               // all with the same frame count
  std::vector<std::pair<int, int>> marks;  // frame ranges [first, end) to mark, e.g. an in-between gap
  std::string mark_label = "gap";
  bool side_by_side = false;  // the layout it opens in
  bool has_camera = false;
  CameraView camera;
  // Points on a scene's surface (scene_surface_points: the zero level of its SDF), drawn as dots.
  std::vector<Eigen::Vector3d> surface = {};
};

// The viewer's copy of a camera and the keypoints it saw (frames x J x 3).
CameraView camera_view(const Camera& camera, std::vector<double> keypoints);

// The k-th of the viewer's track colours (CSS), repeating after eight.
const char* track_color(size_t k);

// A scene on `skeleton`'s hierarchy with foot-contact markers on its ankles and feet.
Scene body_scene(const Skeleton& skeleton, std::string title, std::string note, std::vector<Track> tracks);

// The page. Opened with the fragment #selftest it draws frame 0, moves the slider and writes what
// changed on the canvas into <pre id="selftest"> (the headless-browser test reads it).
std::string viewer_html(const Scene& scene);

}  // namespace nrmf::report
