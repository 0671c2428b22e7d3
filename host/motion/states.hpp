// Motion states of DESIGN §2 for the 21 modelled joints: theta_t, body-frame angular velocity
// omega_t = Log(R_t^T R_{t+1}) fps and acceleration a_t = (omega_{t+1} - omega_t) fps.
#pragma once

#include <vector>

#include "host/motion/motion.hpp"

namespace nrmf {

struct MotionStates {
  int frames = 0;  // T: theta has T rows, omega T-1, acc T-2
  int joints = 0;  // modelled joints (all but the root)
  double fps = kInternalFps;
  std::vector<Quatd> theta;            // T x joints
  std::vector<Eigen::Vector3d> omega;  // (T-1) x joints, rad/s
  std::vector<Eigen::Vector3d> acc;    // (T-2) x joints, rad/s^2
};

MotionStates compute_states(const Motion& m);

// Explicit Euler with the same conventions, from theta_0, omega_0 and the accelerations:
// theta_{t+1} = theta_t Exp(omega_t / fps), omega_{t+1} = omega_t + a_t / fps. Returns
// `steps + 1` poses (steps <= acc rows + 1).
std::vector<Quatd> integrate_states(const Quatd* theta0, const Eigen::Vector3d* omega0, const Eigen::Vector3d* acc, int steps, int joints,
                                    double fps);

}  // namespace nrmf
