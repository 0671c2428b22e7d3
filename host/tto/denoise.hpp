// The denoising task (DESIGN §8 recipe): noisy 3-D joints (T, 22, 3) -> bone lengths (medians of
// the smoothed bones), per-frame IK, Stage I (data + smoothness + the frame priors) and Stage II
// (+ the temporal fields), both by Adam on the manifold; long clips in overlapping windows.
#pragma once

#include <functional>
#include <vector>

#include "host/model/model.hpp"
#include "host/tto/langevin.hpp"
#include "host/tto/prior.hpp"
#include "host/tto/scene.hpp"
#include "host/tto/task_result.hpp"

namespace nrmf::tto {

// Each default's sweep: results/denoise/tuning.md.
struct DenoiseOptions {
  PriorOptions priors;                          // the priors and their weights (the defaults are denoise's)
  double w_smooth = 12.0;                       // keeps Acc Err under the best smoothing's with the widest margin
  double w_contact = 100, w_penetration = 100;  // foot-floor terms from the start's contacts (0: off)
  SceneOptions scene;                           // a scene the body must stay out of and stand on (--scene)
  int refine_every = 0;                         // integrator refinement every this many Stage II iterations (0: never; it cost 3 mm)
  // 60 iterations a stage cost 0.12 mm, 240 raised Acc Err; 5 to 30 IK steps moved 0.01 mm.
  int ik_iterations = 15, stage1_iterations = 120, stage2_iterations = 120;
  bool window_with_score = false;                               // the window Gaussian's energy beside the score prior (every joint seen)
  bool window_init = true;                                      // IK to the window prior's Wiener filter of the joints (every joint seen)
  double lr_rotation = 0.01, lr_root = 0.004, lr_bone = 0.001;  // Adam's rates; half or twice: within 0.1 mm
  double shared_scale = 0.3;                                    // AdamRates::shared_scale
  // The last stage's rates decay over this fraction of its iterations to lr_final of themselves
  // (StageRun::decay_fraction; 0: off). Off: on the disjoint tuning part (24 windows) 0.25 / 0.5 /
  // 1 with 0.05 gave 14.31 / 14.31 / 14.32 mm against 14.32 and Acc Err 2.89-2.94 against 2.88
  // (results/denoise/disjoint/tuning_lr_decay*.md), no gain; but it makes the result stable: a
  // 1e-9 m input change moved a 45-frame walk's result by 13.7 mm without it, 0.6 mm with 0.5 /
  // 0.05, 0.45 mm with 1 / 0.01 (a 95-frame CMU walk: 1.9 mm, 0.6, 1e-7). Turning it on means
  // regenerating every table that denoises.
  double lr_decay = 0, lr_final = 0.05;
  bool stage2 = true;              // Stage II runs when this is set and a temporal field is on
  double init_sigma = 4.0;         // frames of the smoothing the IK start fits (without the window filter)
  std::vector<double> visibility;  // T x 22 weights, 0 = hidden (its value is ignored); empty: all seen
  // Hidden joints filled by annealed Langevin sampling of the trajectory field before the IK start
  // (with `trajectory` among the priors and the model holding the field), the seen ones clamped.
  // Off: on 8 windows of the disjoint tuning part it raised the hidden joints' error from 185 to
  // 249 mm (below 0.9 m hidden) and 258 to 315 mm (lower body), Acc Err 2.5 to 15.6.
  bool fill_hidden = false;
  // The trajectory prior with hidden joints too. Off: on the disjoint tuning part (8 windows) it
  // cost the seen joints 1.3 mm with the legs or everything below 0.9 m hidden.
  bool trajectory_when_hidden = false;
  LangevinOptions fill;
  // Hidden joints filled by the window denoiser's annealed in-filling (score_fill) before the IK
  // start, the seen ones given with their noise; with the score prior on. On the disjoint tuning
  // part (12 windows) it took the hidden joints from 247 to 87 mm (below 0.9 m hidden) and 287 to
  // 138 mm (lower body); levels x steps is what counts (12 x 1: 189 mm, 12 x 6: 102, 12 x 12: 87,
  // 12 x 24: 77 at twice the time), stride 3 as good as 1 (results/partial/tuning_fill_steps.md).
  bool score_fill_hidden = true;
  ScoreFillOptions score_fill;
  // Long clips: windows of `window` frames overlapping by `overlap`, blended linearly there, with
  // the clip's bones held, so memory is bounded by the window (about 40 KB a frame).
  int window = 4500, overlap = 60;
  // The clip scaled to the training subjects' size for the optimisation and back (body_scale.hpp;
  // not with a scene, which is in metres of its own).
  bool normalise_body_scale = true;
  std::vector<double> bones;  // fixed bone lengths (22); empty: measured from the clip and optimised
  bool fit_rest = true;       // the rest directions fitted to the clip (else rest_offsets, or canonical)
  bool debias_bones = true;   // the smoothing's leftover noise taken off the bone lengths
  std::vector<Eigen::Vector3d> rest_offsets;
  // Warm start: the first frames' root and rotations (22 per frame), taken as given (how a window
  // continues the previous one's solution).
  std::vector<Eigen::Vector3d> warm_root;
  std::vector<Quatd> warm_rot;
  std::function<void(int done, int total)> progress;  // called after every iteration when set
};

// y: T x 22 noisy joint positions; the fields are the model's on some backend. Throws
// nrmf::Error on non-finite input or T < 3.
TaskResult denoise(const Model& model, const FieldSet& fields, const std::vector<Eigen::Vector3d>& y, int frames, const DenoiseOptions& o);

}  // namespace nrmf::tto
