// Monocular fitting (issue 5, DESIGN §4 fit2d): 2-D keypoints (T, 22, 3: u, v, confidence) and a
// pinhole camera -> 3-D joints. Initialised from a per-frame 3-D estimate (--init) by IK to its
// smoothed joints, or from the keypoints alone (a rest body placed and turned per frame); then
// Adam on reprojection + a weak pull to the initial 3-D joints (monocular depth is ambiguous; only
// the pelvis when the start came from 2-D alone) + smoothness + the pose, velocity and
// acceleration priors.
#pragma once

#include <vector>

#include "host/fields/model.hpp"
#include "host/io/camera.hpp"
#include "host/io/npy.hpp"
#include "host/tto/initialise.hpp"
#include "host/tto/priors.hpp"
#include "host/tto/scene.hpp"
#include "host/tto/task_result.hpp"
#include "kernels/projection/field_set.hpp"
#include "kernels/projection/metric_projection.hpp"

namespace nrmf::tto {

struct Fit2dOptions {
  double w_reprojection = 1e-4;  // per squared pixel
  double w_init = 0.5, w_smooth = 8.0;
  // On the 12 validation windows (fit2d_experiment 12), w_velocity 0.05, 0.1, 0.2, 0.4 gave full
  // fits of 26.82, 26.78, 26.72, 26.65 mm at Acc Err 3.76, 3.73, 3.75, 3.85 m/s^2.
  double w_pose = 0.05, w_velocity = 0.2, w_acceleration = 0.05;
  Priors priors;                             // the learned priors in the energy
  int fibre_iterations = 0, fibre_grid = 8;  // the position-preserving projection after the start (DenoiseOptions)
  int rotation_prior_iterations = 40;        // the rotation prior before it (DenoiseOptions)
  double rotation_prior_tolerance = 1e-6;    // DenoiseOptions
  double rotation_smoothing = 4;             // rad/s (DenoiseOptions)
  // The rotation prior as an energy too (DenoiseOptions). On the 12 validation windows 0, 5e-5,
  // 1e-4, 2e-4, 3e-4, 1e-3 gave 31.00, 30.93, 30.91, 30.97, 31.08, 32.42 mm and 17.6, 17.2, 16.9,
  // 16.5, 16.3, 15.9 deg.
  double w_rotation_prior = 1e-4;
  // The model's window prior (Model::window_prior, `--priors window`) as an energy, windows every
  // window_stride frames, each window's canonical frame taken again from the fit every
  // window_reframe iterations (DenoiseOptions::w_window; here no measured noise sets its scale).
  // It sees what the 2-D keypoints cannot, the depth of the joints over time. On the 12 validation
  // windows, MPJPE / PA-MPJPE / Acc Err:
  // 0: 30.91 / 13.89 / 5.65; 3e-5: 27.46 / 13.37 / 4.22; 5e-5: 26.95 / 13.65 / 3.92;
  // 1e-4: 26.71 / 14.43 / 3.53; 3e-4: 27.78 / 16.80 / 3.07; 1e-3: 32.11 / 21.18 / 2.80.
  // Beyond 5e-5 the body's shape follows the prior's mean rather than the person (PA-MPJPE rises).
  // Stride 2 acts as twice the weight; reframing every 25 iterations instead of 50 changed 0.04 mm.
  // Without a 3-D estimate (fit2d_start from the keypoints alone) it is off: the fit must then move
  // the whole body in depth, and the window energy's gradients, which set Adam's scale, stalled
  // that move (the 2-D-alone rows: 259 -> 432 mm, 194 -> 238 mm with the bones known).
  double w_window = 5e-5;
  int window_stride = 4, window_reframe = 50;
  // The pose projection in the joints' metric after the fit (DenoiseOptions::metric). On the 12
  // validation windows (`fit2d_experiment 12 quick=1`) pose f 0.0295 -> 0.0132, rotation error
  // 16.3 -> 16.1 deg, MPJPE 26.95 both, Acc Err 3.91 -> 3.97 (4.16 without the temporal term);
  // 3 steps at eta 0.5 gave f 0.0205 and Acc Err 3.99.
  MetricProjectionOptions metric;
  int iterations = 250;  // swept on the validation split: 200, 250, 300 gave 37.20, 36.93, 36.74 mm at 1, 1.13, 1.22x the time
  double init_sigma = 2.0;
  std::vector<double> init_mask;  // T x 22 weights of the pull to the initial joints; empty: all 1
  // Bone lengths are free when a 3-D start fixes the scale; from 2-D alone a body scaled about the
  // camera projects the same, so the model's body is kept.
  bool fit_bones = true;
  // The rest directions of the pelvis's and spine3's children fitted to the initial estimate
  // (fit_rest_directions), with the bones; off with fit_bones.
  bool fit_rest = true;
  bool debias_bones = true;  // the estimate's noise taken off its bone lengths (DenoiseOptions)
  // Fixed bone lengths (22; --height or --bones): the scale a start from the keypoints alone cannot
  // see. Set, they are held and replace the ones measured from the start.
  std::vector<double> bones;
  SceneOptions scene;                                 // a scene the body must stay out of and stand on (issue 20; fit2d --scene)
  std::function<void(int done, int total)> progress;  // called after every iteration when set
};

// kp: T x 22 x 3; init: T x 22 joints. Returns the fitted motion and joints.
TaskResult fit2d(const Model& model, const FieldSet& fields, const Camera& cam, const std::vector<double>& kp,
                 const std::vector<Eigen::Vector3d>& init, int frames, const Fit2dOptions& o);

// A start from the 2-D keypoints alone: per frame, the body's depth from the longest focal-
// normalised limb bone (thighs, shins, upper arms) relative to the rest body (foreshortening only
// shortens it), median-filtered over time, the pelvis back-projected at that depth, and the rest
// body turned so its up (pelvis to neck) and left-right (hips) directions match the image's.
std::vector<Eigen::Vector3d> joints_from_keypoints(const Skeleton& body, const Camera& cam, const std::vector<double>& kp, int frames);

// The body scaled uniformly to a rest height (Skeleton::rest_height): what fit2d --height uses.
Skeleton body_with_height(const Skeleton& body, double height);

// The mask for a start from joints_from_keypoints: pull the pelvis only (its depth), not the pose.
std::vector<double> pelvis_only_mask(int frames);

// What the CLI and the Python module share before a fit. A keypoint array (T, 22, 3) checked
// (shape, at least 3 frames, finite, no negative confidence) with the coordinates of missing
// keypoints (confidence 0, which detectors often write as NaN) set to 0; errors name `source`.
std::vector<double> checked_keypoints(const npy::Array& kp, const std::string& source);
// The body to fit: the model's, scaled to a height (> 0) or given the bones of `other` (a
// canonical 22-joint body named `other_source`), which then are held (opt.bones). Then the start:
// `init` when given, else joints_from_keypoints with the pull on the pelvis only and the bones held.
std::vector<Eigen::Vector3d> fit2d_start(const Skeleton& model_body, double height, const Skeleton* other, const std::string& other_source,
                                         const Camera& cam, const std::vector<double>& kp, int frames, std::vector<Eigen::Vector3d> init,
                                         Fit2dOptions& opt);

}  // namespace nrmf::tto
