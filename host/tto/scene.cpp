// The scene terms' body spheres, contacts and their energies (scene.hpp).
#include "host/tto/scene.hpp"

#include "kernels/skeleton/skeleton.hpp"

namespace nrmf::tto {

double bone_radius(int j) {
  // Rough adult limb and torso half-widths (metres) of the bone ending at each SMPL-22 joint:
  // pelvis, hips, spine1, knees, spine2, ankles, spine3, feet, neck, collars, head, shoulders,
  // elbows, wrists. The feet are thin so a foot joint resting on the floor is not "inside" it.
  static const double r[kCanonicalJoints] = {0.10,  0.08, 0.08, 0.10, 0.06, 0.06, 0.10, 0.045, 0.045, 0.10,  0.025,
                                             0.025, 0.05, 0.05, 0.05, 0.09, 0.05, 0.05, 0.04,  0.04,  0.035, 0.035};
  return r[j];
}

std::vector<ScenePoint> body_scene_points() {
  const Skeleton& body = canonical_body();
  std::vector<ScenePoint> points = {{0, 0, 1.0, bone_radius(0)}};
  for (int j = 1; j < body.size(); ++j)
    for (const double s : {1.0 / 3, 2.0 / 3, 1.0}) points.push_back({body.parents[j], j, s, bone_radius(j)});
  return points;
}

double sphere_clearance(const SceneSdf& scene, const ScenePoint& q, const Eigen::Vector3d* P, Eigen::Vector3d* grad) {
  const Eigen::Vector3d p = (1 - q.s) * P[q.parent] + q.s * P[q.child];
  return scene.distance(p, grad) - q.radius;
}

std::vector<double> scene_contacts(const SceneSdf& scene, const std::vector<Eigen::Vector3d>& joints, int T, double fps,
                                   const SceneOptions& o) {
  const int J = kCanonicalJoints;
  std::vector<double> c(size_t(T) * 4, 0.0);
  for (int t = 0; t < T; ++t)
    for (int f = 0; f < 4; ++f) {
      const int j = kFootJoints[f];
      const Eigen::Vector3d& p = joints[size_t(t) * J + j];
      const Eigen::Vector3d& q = joints[size_t(T == 1 ? t : t + 1 < T ? t + 1 : t - 1) * J + j];
      const double speed = (q - p).norm() * fps;
      const double clearance = scene.distance(p) - bone_radius(j);
      c[size_t(t) * 4 + f] = clearance < o.contact_distance && speed < o.contact_speed ? 1.0 : 0.0;
    }
  return c;
}

SceneTerms::SceneTerms(const SceneOptions& o, const std::vector<Eigen::Vector3d>& start_joints, int frames, double fps) : o_(o) {
  if (!o.scene) return;
  points_ = body_scene_points();
  if (o.w_contact > 0) contact_ = scene_contacts(*o.scene, start_joints, frames, fps, o);
}

double SceneTerms::add(PositionTerms& p) const {
  if (!o_.scene) return 0;
  double e = o_.w_penetration > 0 ? p.scene_penetration(*o_.scene, points_, o_.w_penetration) : 0.0;
  if (o_.w_contact > 0) e += p.scene_contact(*o_.scene, contact_, o_.w_contact);
  return e;
}

}  // namespace nrmf::tto
