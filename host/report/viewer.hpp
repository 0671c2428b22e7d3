// The offline motion viewer (issue 7): one self-contained HTML file per result, its data inline and
// a few hundred lines of plain JavaScript on a canvas (no network): skeletons side by side or
// overlaid, play/pause, frame slider, drag to orbit, wheel to zoom, ground grid, foot contacts.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "kernels/skeleton/skeleton.hpp"

namespace nrmf::report {

struct Track {
  std::string name, color;              // CSS colour
  std::vector<Eigen::Vector3d> joints;  // frames x J, metres, Y up
};

struct Scene {
  std::string title, note;
  double fps = 30;
  std::vector<int> parents;   // per joint, -1 for the root
  std::vector<int> feet;      // joints that get foot-contact markers
  std::vector<Track> tracks;  // all with the same frame count
};

// A scene on `skeleton`'s hierarchy with foot-contact markers on its ankles and feet.
Scene body_scene(const Skeleton& skeleton, std::string title, std::string note, std::vector<Track> tracks);

// The page. Opened with the fragment #selftest it draws frame 0, moves the slider and writes what
// changed on the canvas into <pre id="selftest"> (the headless-browser test reads it).
std::string viewer_html(const Scene& scene);

}  // namespace nrmf::report
