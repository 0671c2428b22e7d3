// Procedural gait: sinusoidal hip/knee/shoulder/elbow angles and a bobbing root (no data needed).
#include "host/motion/synthetic.hpp"

#include <cmath>

namespace nrmf {

using Eigen::Vector3d;

Motion synthetic_walk(int frames) {
  Motion m;
  m.skeleton = canonical_body();
  m.fps = kInternalFps;
  m.frames = frames;
  const int J = m.joints();
  const Skeleton& s = m.skeleton;
  auto idx = [&](const char* n) { return s.index_of(n); };
  m.root.resize(frames);
  m.local.assign(size_t(frames) * J, Quatd::identity());
  const double period = 1.1, speed = 1.1;
  for (int t = 0; t < frames; ++t) {
    const double time = t / m.fps, ph = 2 * M_PI * time / period;
    m.root[t] = Vector3d(0.0, 0.93 + 0.02 * std::cos(2 * ph), speed * time);
    auto set = [&](const char* name, const Vector3d& xi) { m.rotation(t, idx(name)) = so3::canonical_hemisphere(so3::exp_quat(xi)); };
    set("pelvis", Vector3d(0, 0.08 * std::sin(ph), 0));
    // Hip flexion swings the thigh forward (rotation about -X); the knee folds back (about +X).
    set("left_hip", Vector3d(-0.45 * std::sin(ph), 0, 0));
    set("right_hip", Vector3d(0.45 * std::sin(ph), 0, 0));
    set("left_knee", Vector3d(0.35 + 0.35 * std::cos(ph), 0, 0));
    set("right_knee", Vector3d(0.35 - 0.35 * std::cos(ph), 0, 0));
    set("left_ankle", Vector3d(0.1 * std::sin(ph), 0, 0));
    set("right_ankle", Vector3d(-0.1 * std::sin(ph), 0, 0));
    set("spine2", Vector3d(0.05, -0.05 * std::sin(ph), 0));
    // Arms hang (about Z from the T-pose) and swing against the legs.
    set("left_shoulder", Vector3d(0.35 * std::sin(ph), 0, -1.25));
    set("right_shoulder", Vector3d(-0.35 * std::sin(ph), 0, 1.25));
    set("left_elbow", Vector3d(0, -0.3 - 0.15 * std::sin(ph), 0));
    set("right_elbow", Vector3d(0, 0.3 - 0.15 * std::sin(ph), 0));
  }
  return m;
}

}  // namespace nrmf
