// The denoising task (issue 5 item 4, DESIGN §8 recipe): noisy 3-D joints (T, 22, 3) -> bone
// lengths (medians of the noisy bones), per-frame IK (Levenberg-Marquardt on the FK Jacobian) to
// lightly smoothed joints,
// Stage I (data + pose prior + smoothness) and Stage II (+ velocity and acceleration priors),
// both by Adam on the manifold (right-plus updates). Returns the motion and per-stage timings.
#pragma once

#include <string>
#include <vector>

#include "host/fields/model.hpp"
#include "host/motion/motion.hpp"
#include "host/tto/energies.hpp"
#include "host/tto/initialise.hpp"
#include "host/tto/priors.hpp"
#include "host/tto/scene.hpp"
#include "host/tto/task_result.hpp"
#include "kernels/projection/field_set.hpp"
#include "kernels/projection/metric_projection.hpp"

namespace nrmf::tto {

struct DenoiseOptions {
  // Defaults from the search in results/denoise/summary.md (validation split). With fitted rest
  // directions, on 24 middle windows: w_smooth 8, 12, 16 gave 18.35, 18.41, 18.54 mm and Acc Err
  // 3.93, 3.63, 3.42 against the best smoothing's 3.58; 16 keeps both below the smoothing. With
  // the rotation prior's energy 10, 12, 16 gave 16.95, 17.02, 17.20 mm and Acc Err 3.61, 3.48,
  // 3.33: 16 still keeps the widest margin under the smoothing's Acc Err.
  // With the window prior (w_window 0.1) on the 24 windows: w_smooth 8, 12, 16 gave 15.46, 15.63,
  // 15.80 mm and Acc Err 3.48, 3.28, 3.19; 12 keeps an 8 % margin under the smoothing's 3.58.
  // With the hard-negative model, w_velocity 0.05, 0.2, 0.4 gave 15.57, 15.52, 15.50 mm and Acc
  // Err 3.06, 3.04, 3.12 (denoise_experiment 24 quick=1), but at 0.2 the 60-frame windows' pose f
  // rose to 2.1x the clean frames' (1.9x at 0.05; the issue 14 floor is 2x), so denoise keeps 0.05
  // where fit2d takes 0.2 (Fit2dOptions).
  double w_pose = 0.05, w_velocity = 0.05, w_acceleration = 0.05, w_smooth = 12.0;
  // Foot-floor terms (0: off; tuned in results/denoise): contacts and the floor come from the initialisation (feet within
  // 5 cm of the floor, the 2nd percentile of foot heights, moving slower than 0.5 m/s).
  double w_contact = 100, w_penetration = 100;
  SceneOptions scene;  // a scene the body must stay out of and stand on (issue 20; denoise --scene)
  // Integrator refinement (DESIGN §8): every this many Stage II iterations (0: never) each frame
  // after the first is re-made by one RMF-Integrator step from the frame before (its velocity and
  // the resulting pose projected onto the fields' sets).
  int refine_every = 0;
  // After Stage II: every frame's pose projected onto the pose field's set in the joint positions'
  // metric (kernels/projection/metric_projection.hpp; metric.max_iterations 0: off), part of the
  // pose prior. On the 24 validation windows (90 frames, `denoise_experiment 24 quick=1`) it took
  // the output's pose f from 0.0312 to 0.0032 (clean frames 0.0024), MPJPE 15.63 -> 15.60 mm, Acc
  // Err 3.27 -> 3.23, rotation error 12.5 -> 12.0 deg. Swept there: rotation_cost 1e-4, 1e-3, 1e-2
  // (5 steps, eta 0.5) left f at 0.0155, 0.0104, 0.0075 (MPJPE 15.61, 15.59, 15.67); 10 steps at
  // eta 1 and 3e-3 reach tolerance 2e-3 on most frames; without the temporal term (temporal_sigma
  // 0) Acc Err rose to 3.32, with sigma 2, 3 f was 0.0035, 0.0036. Plain RMF-Grad instead (each of
  // the last 10-60 Stage II iterations ending in a pose projection, a projected gradient) reached
  // f 0.001 but MPJPE 18.8-29 mm: the field's own direction moves the joints. Letting a frame's
  // rotation cost grow where its steps go badly (max_cost_growth 10, 100; no temporal term)
  // lowered f to 0.0019, 0.0016 for 15.73, 15.97 mm and Acc Err 3.55, 3.96 against 3.32: the
  // frames the field cannot settle cheaply are better left.
  MetricProjectionOptions metric;
  int ik_iterations = 15, stage1_iterations = 120, stage2_iterations = 120;
  // Rotations positions cannot see (twists about single-child bones, the leaves): projected onto
  // the pose field within the position-preserving fibre (kernels/projection/fibre_projection.hpp)
  // after the initialisation, with this many iterations (0: off), and again every fibre_every
  // iterations of the stages (0: never).
  // On 24 validation windows (90 frames), 10 iterations after an 8-angle search brought the
  // global-rotation error from 41 to 30 deg and the output's pose f from 0.31 to 0.16, MPJPE
  // within 0.02 mm; the rotation prior below does better (27 -> 24 deg, leaves 38 -> 30), and this
  // projection after it lowers f but turns the leaves away (30 -> 54 deg), so it is off.
  int fibre_iterations = 0, fibre_every = 0;
  int fibre_grid = 8;  // FibreProjectionOptions::grid of the projection after the initialisation
  // The model's rotation prior (Model::rotation_prior) fitted within the fibre over the clip after
  // the initialisation, Levenberg-Marquardt steps (0: off); part of the pose prior. Most clips
  // converge in a few steps, those that start with twists far off in 20-40.
  int rotation_prior_iterations = 40;
  // Its relative cost decrease that ends the fit (FibrePriorFitOptions::function_tolerance):
  // Ceres' default; polishing on to 1e-8 took 0.03 s of a 300-frame clip and changed neither the
  // 24 validation windows' metrics nor the 12 fit2d windows'.
  double rotation_prior_tolerance = 1e-6;
  // rad/s: FibrePriorFitOptions::smoothing times the fps, a prior on rotation velocities, so part
  // of the velocity prior (off without it). On the 24 validation windows (40 steps, independent
  // joints) 0, 1, 2, 4 gave 16.1, 14.6, 14.6, 14.5 deg over the joints with a child.
  double rotation_smoothing = 4;
  // The rotation prior as an energy in both stages too (rotation_prior_energy; 0: off), where the
  // joints can move: it holds knees and elbows near their hinges. On the 24 validation windows
  // 0, 1e-4, 2e-4, 3e-4, 5e-4, 1e-3, 3e-3 gave 17.42, 17.31, 17.24, 17.20, 17.19, 17.47, 19.94 mm
  // and 13.2, 13.0, 12.8, 12.6, 12.4, 12.0, 12.0 deg; 3e-4 sits in the middle of the flat part.
  double w_rotation_prior = 3e-4;
  // The model's window prior (Model::window_prior, `--priors window`) as an energy in both stages,
  // weighted as a Gaussian posterior weighs it against the data: w_window times the noise variance
  // measured on the input (bone_noise_variance / 2) times window_stride / length, so that every
  // frame counts about once. Windows start every window_stride frames; their canonical frames come
  // from the motion at the start of each stage.
  // On the 24 validation windows (w_smooth 8): 0.03, 0.1, 0.3 gave 15.55, 15.46, 15.86 mm
  // (w_smooth 16: 0.1, 0.3 gave 15.80, 16.18); 1 over-smooths (8 windows: 16.4 against 14.9 at 0.1)
  // because the skeleton cannot follow the prior's windows exactly (its rest offsets are not the
  // capture's), so the prior and the joints pull apart.
  double w_window = 0.1;
  int window_stride = 4;  // 2 and 4 gave the same 15.63 mm and Acc Err (3.28, 3.27); 4 costs less
  // The IK initialisation fits the window prior's Wiener filter of the joints
  // (window_prior_filter) instead of Gaussian-smoothed joints (with the window prior on and every
  // joint seen).
  bool window_init = true;
  double lr_rotation = 0.01, lr_root = 0.004, lr_bone = 0.001;
  double shared_scale = 0.3;  // AdamRates::shared_scale; on validation 0, 0.3, 1 gave 24.62, 24.49, 24.60 mm
  Priors priors;              // the learned priors in the energy (none: data, smoothness and foot terms only)
  PriorPenalty penalty = PriorPenalty::Linear;
  bool stage2 = true;       // Stage II runs when this is set and a velocity or acceleration prior is on
  double init_sigma = 4.0;  // the IK initialisation fits Gaussian-smoothed joints (frames; 0: raw)
  // Partial observations: T x 22 weights, 0 = hidden (its value is ignored), 1 = seen; empty: all
  // seen. Hidden joints come from the skeleton, the prior and smoothness alone.
  std::vector<double> visibility;
  // Long clips: more than `window` frames are denoised in windows of that length overlapping by
  // `overlap` frames, blended linearly there, with bone lengths measured once on the whole clip
  // and held, so the optimisation's memory is bounded by the window (about 40 KB a frame).
  int window = 4500, overlap = 60;
  std::vector<double> bones;  // fixed bone lengths (22); empty: measured from the clip and optimised
  // The rest directions of the children of the pelvis and spine3 fitted to the clip
  // (fit_rest_directions) instead of the canonical ones; rest_offsets: fixed offsets (22) instead.
  bool fit_rest = true;
  // Bone lengths with the smoothed noise taken off (initialise_from_joints). On 12 validation
  // windows (90 frames, 4 cm): MPJPE 17.30 -> 16.24 mm, rotation error 23.4 -> 16.9 deg.
  bool debias_bones = true;
  std::vector<Eigen::Vector3d> rest_offsets;
  // Warm start: the first frames' root and rotations (22 per frame) are taken as given instead of
  // by IK, and IK continues from them (how a window continues the previous one's solution).
  std::vector<Eigen::Vector3d> warm_root;
  std::vector<Quatd> warm_rot;
  std::function<void(int done, int total)> progress;  // called after every iteration when set
};

// y: T x 22 noisy joint positions; the fields are the model's on some backend. Throws
// nrmf::Error on non-finite input or T < 3.
TaskResult denoise(const Model& model, const FieldSet& fields, const std::vector<Eigen::Vector3d>& y, int frames, const DenoiseOptions& o);

}  // namespace nrmf::tto
