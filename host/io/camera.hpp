// The pinhole camera of DESIGN §4 (CAM.json): world -> camera x_c = R X + t, OpenCV axes
// (x right, y down, z forward), u = fx x/z + cx, v = fy y/z + cy.
#pragma once

#include <Eigen/Core>
#include <string>

namespace nrmf {

struct Camera {
  double fx = 1000, fy = 1000, cx = 500, cy = 500;
  int width = 1000, height = 1000;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d to_camera(const Eigen::Vector3d& X) const { return R * X + t; }
  Eigen::Vector2d project(const Eigen::Vector3d& X) const;
  // d(u, v) / dX (2 x 3) at X.
  Eigen::Matrix<double, 2, 3> project_jacobian(const Eigen::Vector3d& X) const;
};

// Throws nrmf::Error naming the file and the field for malformed JSON, missing keys, non-finite
// values, a non-rotation R or non-positive focal lengths.
Camera read_camera(const std::string& path);
Camera parse_camera(const std::string& text, const std::string& source);

}  // namespace nrmf
