// The denoising protocols' corruptions (docs/benchmarks.md): i.i.d. Gaussian noise on joint
// positions (the paper's text, HuMoR: joints:0.04) or RoHM's Gaussian on every joint's Euler angles
// (extrinsic 'zxy' in degrees, the root's too, then forward kinematics: euler:5, as the NRMF
// authors' released code perturbs).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "host/motion/motion.hpp"

namespace nrmf {

struct NoiseSpec {
  enum class Kind { Joints, Euler };
  Kind kind = Kind::Joints;
  double level = 0.04;            // metres (Joints) or degrees (Euler)
  std::string to_string() const;  // "joints:0.04", "euler:5"
};

// "joints:SIGMA_M" or "euler:DEGREES"; throws nrmf::Error on anything else or a level outside
// (0, 1 m] / (0, 90 deg].
NoiseSpec parse_noise(const std::string& text);

// The observed joints (frames x joints) of the motion under the noise, from this seed.
std::vector<Eigen::Vector3d> noisy_joints(const Motion& m, const NoiseSpec& noise, uint64_t seed);

// One rotation with Gaussian noise of sigma radians on its extrinsic z, x, y Euler angles
// (R = Ry Rx Rz, scipy's 'zxy').
Quatd perturb_euler_zxy(const Quatd& q, double sigma, std::mt19937_64& rng);

}  // namespace nrmf
