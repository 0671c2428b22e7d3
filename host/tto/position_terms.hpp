// Energies of joint positions with analytic gradients (DESIGN §8): the 3-D joint and 2-D
// reprojection data terms, smoothness, the window prior's cost, foot-floor and scene terms, all on
// one forward-kinematics pass with one backward pass through the FK Jacobian transposes.
#pragma once

#include <vector>

#include "host/io/camera.hpp"
#include "host/tto/variables.hpp"
#include "kernels/priors/trajectory_field.hpp"
#include "kernels/priors/window_prior.hpp"
#include "kernels/priors/window_prior_evaluator.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf {
struct SceneSdf;
}

namespace nrmf::tto {

struct ScenePoint;
constexpr int kFootJoints[4] = {7, 8, 10, 11};  // SMPL-22 left/right ankle, left/right foot

// Each term returns its (weighted) value and accumulates dE/dp; add_gradient then runs one
// backward pass for all.
class PositionTerms {
 public:
  PositionTerms(const Variables& v, bool want_gradient);
  // 1/2 sum_t sum_i m_ti |p_ti - y_ti|^2 (mask: frames x 22 weights, empty = all ones).
  double joints(const std::vector<Eigen::Vector3d>& y, const std::vector<double>& mask, double w = 1);
  // 1/2 sum_t sum_i c_ti |pi(p_ti) - k_ti|^2: 2-D reprojection with confidences (kp: frames x 22
  // x (u, v, c); c = 0 means missing). Points behind the camera are skipped.
  // per_frame: one camera per frame (a moving camera) instead of `cam`.
  double reprojection(const Camera& cam, const std::vector<double>& kp, double w = 1, const std::vector<Camera>* per_frame = nullptr);
  // w/2 sum_t sum_i |p_{t+1,i} - 2 p_ti + p_{t-1,i}|^2.
  double smoothness(double w);
  // The priors over windows of joints judge the joints of the prior body (Variables::prior_bone;
  // docs/method.md "The training body"), and their gradient goes back through its kinematics.
  // w window_prior_cost over the given windows (their frames held fixed).
  double window_prior(WindowPriorEvaluator& p, const std::vector<WindowFrame>& windows, double w);
  // w/2 sum over the windows of their squared distance by the trajectory field (frames held fixed).
  double trajectory(TrajectoryFieldEvaluator& f, const std::vector<WindowFrame>& windows, double w);
  // joints() on the prior body's joints (the score prior's pull to the denoiser's output).
  double prior_joints(const std::vector<Eigen::Vector3d>& y, const std::vector<double>& mask, double w);
  // Foot-floor terms (Y up) on the ankles and feet: w/2 sum c_tf |dp_xz|^2 over consecutive frames
  // in contact (contact: frames x 4 weights for joints 7, 8, 10, 11, fixed for the optimisation),
  // and w_pen/2 sum max(0, floor - y)^2 for every foot point below the floor.
  double foot_contact(const std::vector<double>& contact, double w);
  double floor_penetration(double floor, double w);
  // Scene terms: w/2 sum clearance^2 over the spheres that penetrate the scene, and w/2 sum c_tf
  // clearance^2 over the foot joints in contact (contact: frames x 4, kFootJoints), which pulls
  // them onto the surface from either side. With a plane's SDF and spheres of radius 0 on the foot
  // joints, scene_penetration is floor_penetration.
  double scene_penetration(const SceneSdf& scene, const std::vector<ScenePoint>& points, double w);
  double scene_contact(const SceneSdf& scene, const std::vector<double>& contact, double w);
  void add_gradient(Gradient* g) const;

 private:
  template <typename Cost>
  double per_joint(double w, Cost cost);
  void prior_body();  // computes the prior body's joints on first use
  const Variables& v_;
  Skeleton s_, prior_s_;
  std::vector<Eigen::Vector3d> P_, dEdp_, prior_P_, prior_dEdp_;
  std::vector<Quatd> G_, prior_G_;
  bool grad_, own_body_;
};

// One term alone with its own backward pass (the tests' finite differences use these).
double joints_energy(const Variables& v, const std::vector<Eigen::Vector3d>& y, const std::vector<double>& mask, Gradient* g);
double reprojection_energy(const Variables& v, const Camera& cam, const std::vector<double>& kp, Gradient* g);
double smoothness(const Variables& v, double w, Gradient* g);

}  // namespace nrmf::tto
