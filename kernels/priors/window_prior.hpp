// The window prior: a Gaussian over short windows of joint positions, each
// window centred and turned to face +x, kept as probabilistic PCA (a rank-k covariance plus an
// isotropic rest). It knows how joints move together over a third of a second, which
// smoothness does not; host/priors/window_prior estimates it and keeps it in the model file.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

namespace nrmf {

// z = vec over (frame l, joint i, axis) of R (p_{s+l,i} - c) for a window starting at frame s;
// z - mean ~ N(0, U diag(variance) U^T + residual_variance (I - U U^T)).
struct WindowPrior {
  int length = 0;  // frames per window
  int joints = 22;
  Eigen::VectorXd mean;      // length * joints * 3
  Eigen::MatrixXd basis;     // (length * joints * 3) x rank, orthonormal columns
  Eigen::VectorXd variance;  // rank, descending
  double residual_variance = 0;
  bool empty() const { return length == 0; }
  int dimension() const { return length * joints * 3; }
};

// A window's canonical frame, fixed while an optimisation runs: c is the mean of its joints over
// its frames and R the turn about +y that takes the mean left-minus-right hip vector (joints 1, 2)
// to +x.
struct WindowFrame {
  int start = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();
};

// The turn about +y that takes a left-minus-right hip vector to +x (its height ignored): the
// heading every canonical frame of windows of motion removes.
Eigen::Matrix3d heading_turn(const Eigen::Vector3d& hips);

// The windows of a T-frame clip (p: T x joints): starts 0, stride, 2 stride, ... and T - length
// when the last one falls short; none when T < length.
std::vector<WindowFrame> window_frames(const WindowPrior& prior, const Eigen::Vector3d* p, int T, int stride);
// The same for windows of `length` frames of `joints` joints (the trajectory field's).
std::vector<WindowFrame> window_frames(int length, int joints, const Eigen::Vector3d* p, int T, int stride);

// The canonical coordinates z of one window (dimension()).
Eigen::VectorXd window_coordinates(const WindowPrior& prior, const WindowFrame& f, const Eigen::Vector3d* p);

// sum over windows of 1/2 (z - mean)^T C^-1 (z - mean), C the prior's covariance, and, when
// J_cost_p is set, its gradient added into J_cost_p (T x joints) with the frames held fixed.
double window_prior_cost(const WindowPrior& prior, const std::vector<WindowFrame>& windows, const Eigen::Vector3d* p,
                         Eigen::Vector3d* J_cost_p);

// The clip of canonical window coordinates z(k) of windows[k] (each dimension()), every window
// turned and moved back to the clip's frame and averaged over the windows that hold each frame;
// frames no window holds keep y's joints. The Wiener filter's and the window denoiser's last step.
std::vector<Eigen::Vector3d> average_windows(const WindowPrior& prior, const std::vector<WindowFrame>& windows,
                                             const std::function<Eigen::VectorXd(size_t)>& z, const std::vector<Eigen::Vector3d>& y, int T);

// The prior's Wiener filter of noisy joints y (T x joints, i.i.d. noise of variance noise_var per
// coordinate): every window's posterior mean mean + C (C + noise_var I)^-1 (z - mean), the frames
// taken from `framing` (e.g. y smoothed), averaged over the windows that hold each frame. Frames
// no window holds (T < length) are returned as they are.
std::vector<Eigen::Vector3d> window_prior_filter(const WindowPrior& prior, const std::vector<Eigen::Vector3d>& y,
                                                 const std::vector<Eigen::Vector3d>& framing, int T, double noise_var);

}  // namespace nrmf
