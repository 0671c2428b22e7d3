// The trajectory field (docs/method.md "Trajectory fields"): a learned distance field over whole
// windows of joint positions, each window in the window prior's canonical frame (centred, turned to
// face +x), trained on closed-form noise distances instead of nearest neighbours.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "kernels/mlp/evaluator.hpp"
#include "kernels/mlp/field_net.hpp"
#include "kernels/priors/window_prior.hpp"

namespace nrmf {

// f(z) estimates the root-mean-square distance, in metres per coordinate, of a window z (length x
// 22 joints x 3) from the windows people move through: 0 on the data, the noise's RMS on a window
// perturbed by noise. The network is the field network of DESIGN §6 with one "joint" per body
// joint (parents the skeleton's) whose features are that joint's length x 3 coordinates.
struct TrajectoryField {
  int length = 0;
  mlp::FieldNet net;
  bool empty() const { return length == 0; }
  int joints() const { return net.spec.joints; }
  int dimension() const { return length * joints() * 3; }
};

// The architecture for windows of `length` frames of the skeleton with these parents.
mlp::FieldNetSpec trajectory_field_spec(int length, const std::vector<int>& parents);

// The windows of a T-frame clip of `joints` joints, as window_frames does for the window prior.
std::vector<WindowFrame> trajectory_windows(const TrajectoryField& field, const Eigen::Vector3d* p, int T, int stride);

// The field's input for one window: x[j * 3 length + 3 l + a] = (R (p_{s+l,j} - c))_a.
void trajectory_features(int length, int joints, const WindowFrame& f, const Eigen::Vector3d* p, float* x);

// w/2 sum over windows of D f(z)^2 (D the window's dimension: the squared distance in metres) on one
// backend's evaluator, the windows' frames held fixed, its gradient added into J_cost_p (T x joints).
class TrajectoryFieldEvaluator {
 public:
  // eval: the field network on some backend, outliving this.
  TrajectoryFieldEvaluator(const TrajectoryField& field, mlp::FieldEvaluator* eval);
  double cost(const std::vector<WindowFrame>& windows, const Eigen::Vector3d* p, double w, Eigen::Vector3d* J_cost_p);
  // The distances f of the last cost call, one per window.
  const std::vector<float>& distances() const { return f_; }

 private:
  int length_, joints_;
  mlp::FieldEvaluator* eval_;
  std::vector<float> x_, f_, dfdx_;
};

}  // namespace nrmf
