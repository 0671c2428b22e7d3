// Test-time optimisation energies with analytic gradients (issue 5 item 3, DESIGN §1/§8): 3-D joint
// data term with a visibility mask, the pose prior f_R, the velocity and acceleration priors on
// finite differences of the current motion, and position smoothness. Gradients are with respect
// to root translations, right perturbations of every local rotation (joint 0: root orientation)
// and the bone lengths shared by all frames.
#pragma once

#include <limits>
#include <optional>
#include <vector>

#include "host/io/camera.hpp"
#include "host/motion/motion.hpp"
#include "host/tto/scene.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/projection/rotation_prior.hpp"
#include "kernels/projection/window_prior.hpp"
#include "kernels/projection/window_prior_evaluator.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf::tto {

struct Variables {
  Skeleton base;  // topology and rest directions; lengths come from `bone`
  int frames = 0;
  std::vector<Eigen::Vector3d> root;  // frames
  std::vector<Quatd> rot;             // frames x 22
  std::vector<double> bone;           // 22 bone lengths
  Skeleton skeleton() const { return base.with_bone_lengths(bone); }
};

// The motion the variables describe (its skeleton carries the optimised bone lengths).
Motion to_motion(const Variables& v, double fps);

struct Gradient {
  std::vector<Eigen::Vector3d> root;  // frames
  std::vector<Eigen::Vector3d> rot;   // frames x 22, body-frame tangent
  std::vector<double> bone;           // 22
  explicit Gradient(const Variables& v);
  void clear();
  void add(const Gradient& o, double w);  // this += w * o
};

// E = 1/2 sum_t sum_i m_ti |p_ti - y_ti|^2 (mask: frames x 22 weights, empty = all ones).
double joints_energy(const Variables& v, const std::vector<Eigen::Vector3d>& y, const std::vector<double>& mask, Gradient* g);
// E = 1/2 sum_t sum_i c_ti |pi(p_ti) - k_ti|^2: 2-D reprojection with confidences
// (kp: frames x 22 x (u, v, c); c = 0 means missing). Points behind the camera are skipped.
double reprojection_energy(const Variables& v, const Camera& cam, const std::vector<double>& kp, Gradient* g);
// How a prior turns a field value into energy: w f (a constant pull of size w, however close the
// state already is) or w f^2 (a pull that fades as the state reaches the field's zero set, so the
// data decides among states the field cannot tell apart).
enum class PriorPenalty { Linear, Squared };
// E = w sum_t f_R(theta_t) (or its square).
double pose_prior(mlp::FieldEvaluator& pose, const Variables& v, double w, Gradient* g, PriorPenalty p = PriorPenalty::Linear);
// E = w sum_t 1/2 e_t^T C^-1 e_t: the model's Gaussian rotation prior (rotation_prior.hpp) as an
// energy on every frame's local rotations.
double rotation_prior_energy(const RotationPrior& p, const Variables& v, double w, Gradient* g);
// E = w sum_t f_w(w_t | theta_t), w_t = Log(R_t^T R_{t+1}) fps.
double velocity_prior(mlp::FieldEvaluator& vel, const Variables& v, double w, double fps, Gradient* g,
                      PriorPenalty p = PriorPenalty::Linear);
// E = w sum_t f_a(a_t | theta_t, w_t), a_t = (w_{t+1} - w_t) fps.
double acceleration_prior(mlp::FieldEvaluator& acc, const Variables& v, double w, double fps, Gradient* g,
                          PriorPenalty p = PriorPenalty::Linear);
// velocity_prior + acceleration_prior (a null evaluator or zero weight leaves its term out) on one
// pass over the rotation steps both read.
double motion_priors(mlp::FieldEvaluator* vel, double w_vel, mlp::FieldEvaluator* acc, double w_acc, const Variables& v, double fps,
                     Gradient* g, PriorPenalty p = PriorPenalty::Linear);
// E = w/2 sum_t sum_i |p_{t+1,i} - 2 p_ti + p_{t-1,i}|^2.
double smoothness(const Variables& v, double w, Gradient* g);

// The energies of joint positions above on one forward-kinematics pass: each term returns its
// (weighted) value and accumulates dE/dp; add_gradient then runs one backward pass for all.
constexpr int kFootJoints[4] = {7, 8, 10, 11};  // SMPL-22 left/right ankle, left/right foot

class PositionTerms {
 public:
  PositionTerms(const Variables& v, bool want_gradient);
  double joints(const std::vector<Eigen::Vector3d>& y, const std::vector<double>& mask, double w = 1);
  double reprojection(const Camera& cam, const std::vector<double>& kp, double w = 1);
  double smoothness(double w);
  // w window_prior_cost over the given windows (their frames held fixed).
  double window_prior(WindowPriorEvaluator& p, const std::vector<WindowFrame>& windows, double w);
  // Foot-floor terms (Y up) on the ankles and feet: w/2 sum c_tf |dp_xz|^2 over consecutive frames
  // in contact (contact: frames x 4 weights for joints 7, 8, 10, 11, fixed for the optimisation),
  // and w_pen/2 sum max(0, floor - y)^2 for every foot point below the floor.
  double foot_contact(const std::vector<double>& contact, double w);
  double floor_penetration(double floor, double w);
  // Scene terms (issue 20): w/2 sum clearance^2 over the spheres that penetrate the scene, and
  // w/2 sum c_tf clearance^2 over the foot joints in contact (contact: frames x 4, kFootJoints),
  // which pulls them onto the surface from either side. With a plane's SDF and spheres of radius 0
  // on the foot joints, scene_penetration is floor_penetration.
  double scene_penetration(const SceneSdf& scene, const std::vector<ScenePoint>& points, double w);
  double scene_contact(const SceneSdf& scene, const std::vector<double>& contact, double w);
  void add_gradient(Gradient* g) const;

 private:
  template <typename Cost>
  double per_joint(double w, Cost cost);
  const Variables& v_;
  Skeleton s_;
  std::vector<Eigen::Vector3d> P_, dEdp_;
  std::vector<Quatd> G_;
  bool grad_;
};

// A task's scene terms with what stays fixed during its optimisation: the body's spheres and the
// foot contacts of its start (joints: frames x 22). Without a scene they add nothing.
class SceneTerms {
 public:
  SceneTerms(const SceneOptions& o, const std::vector<Eigen::Vector3d>& start_joints, int frames, double fps);
  double add(PositionTerms& p) const;

 private:
  SceneOptions o_;
  std::vector<ScenePoint> points_;
  std::vector<double> contact_;
};

// The window prior as a task's energy: on when the task asks for it (wanted, w > 0, stride > 0)
// and the model has one; windows every `stride` frames whose canonical frames reframe() takes from
// the current motion and holds until its next call. Off, it converts nothing and adds nothing.
class WindowTerm {
 public:
  WindowTerm(const WindowPrior& prior, bool wanted, double w, int stride);
  bool on() const { return evaluator_.has_value(); }
  // The windows of v's current joints; only those holding a frame of [first, last) (in-betweening:
  // windows wholly over known frames are constants).
  void reframe(const Variables& v, double fps, int first = 0, int last = std::numeric_limits<int>::max());
  double add(PositionTerms& p);

 private:
  const WindowPrior& prior_;
  double w_;
  int stride_;
  std::optional<WindowPriorEvaluator> evaluator_;
  std::vector<WindowFrame> windows_;
};

}  // namespace nrmf::tto
