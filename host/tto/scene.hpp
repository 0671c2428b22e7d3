// The scene terms of a task (PositionTerms::scene_penetration and scene_contact): spheres along
// every bone that must stay outside a scene's SDF, and the foot joints that start near a surface,
// which the contact term then holds on it.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "host/io/scene_sdf.hpp"
#include "host/tto/position_terms.hpp"

namespace nrmf::tto {

// The point (1 - s) P_parent + s P_child, a sphere of `radius` metres.
struct ScenePoint {
  int parent = 0, child = 0;
  double s = 1, radius = 0;
};

// Radius of the body around the bone that ends at joint j (SMPL-22; the root's is the pelvis's).
double bone_radius(int j);
// Three spheres per bone (at a third, two thirds and the child joint) and one at the pelvis.
std::vector<ScenePoint> body_scene_points();
// The sphere's signed distance to the scene at its centre minus its radius (< 0: penetrating).
double sphere_clearance(const SceneSdf& scene, const ScenePoint& q, const Eigen::Vector3d* P, Eigen::Vector3d* grad = nullptr);

struct SceneOptions {
  const SceneSdf* scene = nullptr;  // none: no scene terms
  // Penetration: w/2 (clearance)^2 for every sphere inside the scene; contact: w/2 (clearance)^2
  // for every foot joint in contact (the sweep: results/fit2d/tuning.md).
  double w_penetration = 300, w_contact = 1;
  double contact_distance = 0.02;  // a foot joint this near a surface at the start is in contact...
  double contact_speed = 0.5;      // ...when it moves slower than this (m/s)
};

// frames x 4 (kFootJoints) contact weights of a motion's joints (frames x 22) in a scene.
std::vector<double> scene_contacts(const SceneSdf& scene, const std::vector<Eigen::Vector3d>& joints, int frames, double fps,
                                   const SceneOptions& o);

// A task's scene terms with what stays fixed during its optimisation: the body's spheres and the
// foot contacts of its start (frames x 22 joints). Without a scene they add nothing.
class SceneTerms {
 public:
  SceneTerms(const SceneOptions& o, const std::vector<Eigen::Vector3d>& start_joints, int frames, double fps);
  double add(PositionTerms& p) const;

 private:
  SceneOptions o_;
  std::vector<ScenePoint> points_;
  std::vector<double> contact_;
};

}  // namespace nrmf::tto
