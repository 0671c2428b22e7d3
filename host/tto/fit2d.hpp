// Monocular fitting (DESIGN §4 fit2d): 2-D keypoints (T, 22, 3: u, v, confidence) and a
// pinhole camera -> 3-D joints. Initialised from a per-frame 3-D estimate (--init) by IK to its
// smoothed joints, or from the keypoints alone (a rest body placed and turned per frame); then
// Adam on reprojection + a weak pull to the initial 3-D joints (monocular depth is ambiguous; only
// the pelvis when the start came from 2-D alone) + smoothness + the pose, velocity and
// acceleration priors.
#pragma once

#include <vector>

#include "host/model/model.hpp"
#include "host/io/camera.hpp"
#include "host/io/npy.hpp"
#include "host/motion/keypoint_formats.hpp"
#include "host/tto/prior.hpp"
#include "host/tto/scene.hpp"
#include "host/tto/task_result.hpp"

namespace nrmf::tto {

// The prior defaults where fit2d's own sweeps chose otherwise than denoise's (results/fit2d/tuning.md).
PriorOptions fit2d_prior_defaults();

// Each default's sweep: results/fit2d/tuning.md.
struct Fit2dOptions {
  PriorOptions priors = fit2d_prior_defaults();
  double w_reprojection = 1e-4;         // per squared pixel
  double w_init = 0.5, w_smooth = 8.0;  // the pull to the initial 3-D joints (monocular depth) and smoothness
  int iterations = 250;                 // 300 gains 0.2 mm for 1.08x the time
  // Frames of the smoothing the IK start fits: on the disjoint tuning part 1, 2, 4 gave 27.78, 26.53,
  // 25.97 mm (results/fit2d/disjoint_tune/sweep_init_sigma.md).
  double init_sigma = 4.0;
  int ik_iterations = 15;                                         // the initialisation's IK steps per frame; 5 to 30 moved 0.02 mm
  double lr_rotation = 0.005, lr_root = 0.004, lr_bone = 0.0005;  // Adam's rates; half or twice: within 0.05 mm
  std::vector<double> init_mask;                                  // T x 22 weights of the pull to the initial joints; empty: all 1
  // Bone lengths are free when a 3-D start fixes the scale; from 2-D alone a body scaled about the
  // camera projects the same, so the model's body is kept.
  bool fit_bones = true;
  bool fit_rest = true;      // the rest directions fitted to the initial estimate, with the bones
  bool debias_bones = true;  // the estimate's noise taken off its bone lengths (DenoiseOptions)
  // Fixed bone lengths (22; --height or --bones): the scale a start from the keypoints alone cannot
  // see. Set, they are held and replace the ones measured from the start.
  std::vector<double> bones;
  // A moving camera: one per frame (world -> camera of that frame), used instead of `cam`.
  std::vector<Camera> frame_cameras;
  SceneOptions scene;                                 // a scene the body must stay out of and stand on (--scene)
  std::function<void(int done, int total)> progress;  // called after every iteration when set
};

// kp: T x 22 x 3; init: T x 22 joints. Returns the fitted motion and joints.
TaskResult fit2d(const Model& model, const FieldSet& fields, const Camera& cam, const std::vector<double>& kp,
                 const std::vector<Eigen::Vector3d>& init, int frames, const Fit2dOptions& o);

// A start from the 2-D keypoints alone: per frame, the body's depth from the longest focal-
// normalised limb bone (thighs, shins, upper arms) relative to the rest body (foreshortening only
// shortens it), median-filtered over time, the pelvis back-projected at that depth, and the rest
// body turned so its up (pelvis to neck) and left-right (hips) directions match the image's.
// per_frame: one camera per frame instead of `cam`.
std::vector<Eigen::Vector3d> joints_from_keypoints(const Skeleton& body, const Camera& cam, const std::vector<double>& kp, int frames,
                                                   const std::vector<Camera>* per_frame = nullptr);

// The body scaled uniformly to a rest height (Skeleton::rest_height): what fit2d --height uses.
Skeleton body_with_height(const Skeleton& body, double height);

// The mask for a start from joints_from_keypoints: pull the pelvis only (its depth), not the pose.
std::vector<double> pelvis_only_mask(int frames);

// What the CLI and the Python module share before a fit. A keypoint array (T, 22, 3) checked
// (shape, at least 3 frames, finite, no negative confidence) with the coordinates of missing
// keypoints (confidence 0, which detectors often write as NaN) set to 0; errors name `source`.
// Any keypoint layout of keypoint_formats.hpp is first mapped onto the canonical joints.
std::vector<double> checked_keypoints(const npy::Array& kp, const std::string& source, KeypointFormat format = KeypointFormat::Auto);
// The body to fit: the model's, scaled to a height (> 0) or given the bones of `other` (a
// canonical 22-joint body named `other_source`), which then are held (opt.bones). Then the start:
// `init` when given, else joints_from_keypoints with the pull on the pelvis only and the bones held.
std::vector<Eigen::Vector3d> fit2d_start(const Skeleton& model_body, double height, const Skeleton* other, const std::string& other_source,
                                         const Camera& cam, const std::vector<double>& kp, int frames, std::vector<Eigen::Vector3d> init,
                                         Fit2dOptions& opt);

}  // namespace nrmf::tto
