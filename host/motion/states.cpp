// Forward-difference states and their exact re-integration (DESIGN §2).
#include "host/motion/states.hpp"

namespace nrmf {

using Eigen::Vector3d;

MotionStates compute_states(const Motion& m) {
  MotionStates s;
  s.frames = m.frames;
  s.joints = m.joints() - 1;
  s.fps = m.fps;
  const int J = s.joints;
  s.theta.resize(size_t(s.frames) * J);
  for (int t = 0; t < m.frames; ++t)
    for (int j = 0; j < J; ++j) s.theta[size_t(t) * J + j] = m.rotation(t, j + 1);
  const int Tw = std::max(0, m.frames - 1), Ta = std::max(0, m.frames - 2);
  s.omega.resize(size_t(Tw) * J);
  s.acc.resize(size_t(Ta) * J);
  for (int t = 0; t < Tw; ++t)
    for (int j = 0; j < J; ++j) s.omega[size_t(t) * J + j] = so3::minus(s.theta[size_t(t + 1) * J + j], s.theta[size_t(t) * J + j]) * m.fps;
  for (int t = 0; t < Ta; ++t)
    for (int j = 0; j < J; ++j) s.acc[size_t(t) * J + j] = (s.omega[size_t(t + 1) * J + j] - s.omega[size_t(t) * J + j]) * m.fps;
  return s;
}

std::vector<Quatd> integrate_states(const Quatd* theta0, const Vector3d* omega0, const Vector3d* acc, int steps, int J, double fps) {
  std::vector<Quatd> theta(size_t(steps + 1) * J);
  std::vector<Vector3d> w(omega0, omega0 + J);
  for (int j = 0; j < J; ++j) theta[j] = theta0[j];
  for (int t = 0; t < steps; ++t)
    for (int j = 0; j < J; ++j) {
      theta[size_t(t + 1) * J + j] = so3::plus(theta[size_t(t) * J + j], Vector3d(w[j] / fps));
      if (t + 1 < steps) w[j] += acc[size_t(t) * J + j] / fps;
    }
  return theta;
}

}  // namespace nrmf
