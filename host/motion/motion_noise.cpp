// Joint and Euler-angle noise of the denoising protocols (motion_noise.hpp).
#include "host/motion/motion_noise.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "kernels/error.hpp"
#include "kernels/so3/so3.hpp"

namespace nrmf {

std::string NoiseSpec::to_string() const {
  char s[64];
  std::snprintf(s, sizeof s, "%s:%g", kind == Kind::Joints ? "joints" : "euler", level);
  return s;
}

NoiseSpec parse_noise(const std::string& text) {
  const auto colon = text.find(':');
  const std::string kind = text.substr(0, colon), value = colon == std::string::npos ? "" : text.substr(colon + 1);
  NoiseSpec n;
  if (kind == "joints")
    n.kind = NoiseSpec::Kind::Joints;
  else if (kind == "euler")
    n.kind = NoiseSpec::Kind::Euler;
  else
    throw Error("--noise must be joints:SIGMA_M (e.g. joints:0.04) or euler:DEGREES (e.g. euler:5), not '" + text + "'");
  const auto r = std::from_chars(value.data(), value.data() + value.size(), n.level);
  const double cap = n.kind == NoiseSpec::Kind::Joints ? 1.0 : 90.0;
  if (value.empty() || r.ec != std::errc() || r.ptr != value.data() + value.size() || !(n.level > 0 && n.level <= cap))
    throw Error("--noise " + text + ": the level must be a number in (0, " + (cap == 1.0 ? "1] metres" : "90] degrees"));
  return n;
}

Quatd perturb_euler_zxy(const Quatd& q, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0, sigma);
  // Intrinsic Y, X, Z (R = Ry Rx Rz, the middle angle in [-pi/2, pi/2]) is scipy's extrinsic 'zxy'.
  so3::EulerOrder yxz;
  so3::EulerOrder::parse("YXZ", yxz);
  Eigen::Vector3d a = so3::euler_from_matrix(yxz, so3::matrix_from_quat(q.normalized()));
  for (int k = 0; k < 3; ++k) a[k] += g(rng);
  return so3::canonical_hemisphere(so3::quat_from_matrix(so3::matrix_from_euler(yxz, a)));
}

std::vector<Eigen::Vector3d> noisy_joints(const Motion& m, const NoiseSpec& noise, uint64_t seed) {
  std::mt19937_64 rng(seed);
  if (noise.kind == NoiseSpec::Kind::Euler) {
    Motion noisy = m;
    for (Quatd& q : noisy.local) q = perturb_euler_zxy(q, noise.level * M_PI / 180, rng);
    return noisy.joint_positions();
  }
  std::normal_distribution<double> g(0, noise.level);
  std::vector<Eigen::Vector3d> y = m.joint_positions();
  for (auto& p : y) p += Eigen::Vector3d(g(rng), g(rng), g(rng));
  return y;
}

}  // namespace nrmf
