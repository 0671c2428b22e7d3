// Motion error metrics shared by the demo report and the experiments (DESIGN §6): MPJPE and the
// acceleration error in global coordinates, foot skating, and per-frame and per-joint breakdowns.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <vector>

namespace nrmf::report {

// Mean per-joint position error in millimetres.
inline double mpjpe_mm(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]).norm();
  return a.empty() ? 0.0 : 1000 * s / double(a.size());
}

// Mean over frames and joints of |a_pred - a_gt| with a = (x_{t+1} - 2 x_t + x_{t-1}) fps^2 (m/s^2).
inline double acc_error(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b, int frames, int joints,
                        double fps = 30.0) {
  double s = 0;
  long n = 0;
  for (int t = 1; t + 1 < frames; ++t)
    for (int j = 0; j < joints; ++j) {
      auto acc = [&](const std::vector<Eigen::Vector3d>& x) {
        return Eigen::Vector3d((x[size_t(t + 1) * joints + j] - 2 * x[size_t(t) * joints + j] + x[size_t(t - 1) * joints + j]) * fps * fps);
      };
      s += (acc(a) - acc(b)).norm();
      ++n;
    }
  return n ? s / double(n) : 0.0;
}

// Foot skating (mm per frame): the mean horizontal displacement of the ankles and feet (SMPL-22
// joints 7, 8, 10, 11) between consecutive frames in which the joint is in contact, i.e. within
// `contact_m` of the lowest foot height of the clip in both frames (Y up).
inline double foot_skating_mm(const std::vector<Eigen::Vector3d>& x, int frames, int joints, double contact_m = 0.05) {
  const int feet[4] = {7, 8, 10, 11};
  double floor = 1e300;
  for (int t = 0; t < frames; ++t)
    for (int f : feet) floor = std::min(floor, x[size_t(t) * joints + f].y());
  double s = 0;
  long n = 0;
  for (int t = 0; t + 1 < frames; ++t)
    for (int f : feet) {
      const Eigen::Vector3d& p = x[size_t(t) * joints + f];
      const Eigen::Vector3d& q = x[size_t(t + 1) * joints + f];
      if (p.y() - floor > contact_m || q.y() - floor > contact_m) continue;
      s += Eigen::Vector2d(q.x() - p.x(), q.z() - p.z()).norm();
      ++n;
    }
  return n ? 1000 * s / double(n) : 0.0;
}

// Per frame: the mean joint error in millimetres.
inline std::vector<double> frame_errors_mm(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b, int joints) {
  std::vector<double> e(a.size() / size_t(joints), 0.0);
  for (size_t i = 0; i < a.size(); ++i) e[i / size_t(joints)] += 1000 * (a[i] - b[i]).norm() / joints;
  return e;
}

// Per joint: the mean error over frames in millimetres.
inline std::vector<double> joint_errors_mm(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b, int joints) {
  std::vector<double> e(size_t(joints), 0.0);
  const double frames = double(a.size() / size_t(joints));
  for (size_t i = 0; i < a.size(); ++i) e[i % size_t(joints)] += 1000 * (a[i] - b[i]).norm() / frames;
  return e;
}

}  // namespace nrmf::report
