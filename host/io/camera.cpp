// CAM.json parsing and pinhole projection with its Jacobian.
#include "host/io/camera.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "host/io/json_text.hpp"
#include "host/io/text_file.hpp"
#include "kernels/error.hpp"

namespace nrmf {

Eigen::Vector2d Camera::project(const Eigen::Vector3d& X) const {
  const Eigen::Vector3d c = to_camera(X);
  return {fx * c.x() / c.z() + cx, fy * c.y() / c.z() + cy};
}

Eigen::Matrix<double, 2, 3> Camera::project_jacobian(const Eigen::Vector3d& X) const {
  const Eigen::Vector3d c = to_camera(X);
  const double iz = 1.0 / c.z();
  Eigen::Matrix<double, 2, 3> dpc;
  dpc << fx * iz, 0, -fx * c.x() * iz * iz, 0, fy * iz, -fy * c.y() * iz * iz;
  return dpc * R;
}

Camera read_camera(const std::string& path) { return parse_camera(io::read_file(path), path); }

Camera parse_camera(const std::string& text, const std::string& path) {
  const nlohmann::json j = io::parse_json_object(text, path);
  auto number = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_number()) throw Error(path + ": missing number '" + key + "'");
    const double v = j[key].get<double>();
    if (!std::isfinite(v)) throw Error(path + ": '" + key + "' is not finite");
    return v;
  };
  Camera c;
  c.fx = number("fx"), c.fy = number("fy"), c.cx = number("cx"), c.cy = number("cy");
  const double w = number("width"), h = number("height");
  if (!(w >= 1 && w <= 1e6 && h >= 1 && h <= 1e6) || w != std::floor(w) || h != std::floor(h))
    throw Error(path + ": 'width' and 'height' must be whole numbers of pixels in 1..1000000");
  c.width = int(w), c.height = int(h);
  if (!(c.fx > 0 && c.fy > 0)) throw Error(path + ": focal lengths must be positive");
  if (!j.contains("R") || !j["R"].is_array() || j["R"].size() != 3) throw Error(path + ": 'R' must be a 3x3 array");
  for (int r = 0; r < 3; ++r) {
    if (!j["R"][r].is_array() || j["R"][r].size() != 3) throw Error(path + ": 'R' must be a 3x3 array");
    for (int k = 0; k < 3; ++k) {
      if (!j["R"][r][k].is_number()) throw Error(path + ": 'R' must hold numbers");
      c.R(r, k) = j["R"][r][k].get<double>();
    }
  }
  if (!c.R.allFinite() || (c.R * c.R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-4 || c.R.determinant() < 0)
    throw Error(path + ": 'R' is not a rotation matrix");
  if (!j.contains("t") || !j["t"].is_array() || j["t"].size() != 3) throw Error(path + ": 't' must be an array of 3 numbers");
  for (int k = 0; k < 3; ++k) {
    if (!j["t"][k].is_number()) throw Error(path + ": 't' must hold numbers");
    c.t[k] = j["t"][k].get<double>();
  }
  if (!c.t.allFinite()) throw Error(path + ": 't' is not finite");
  return c;
}

}  // namespace nrmf
