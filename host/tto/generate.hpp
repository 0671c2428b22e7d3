// Generation (DESIGN §1 tasks): motions rolled out by the RMF-Integrator from random
// states. A start pose is a draw of the rotation prior projected onto the pose field's zero-level
// set, its velocity a random small velocity projected onto the velocity field's. The fields model the 21
// non-root joints only, so the rest comes from host/tto/grounding: the torso is kept near upright
// during the rollout and the root follows the planted feet over a floor.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "host/model/model.hpp"
#include "host/tto/grounding.hpp"
#include "host/tto/langevin.hpp"
#include "kernels/projection/rmf_integrator.hpp"
#include "host/motion/motion.hpp"

namespace nrmf::tto {

// integrator: the RMF-Integrator's projected rollout of the per-frame fields; langevin: the
// trajectory field's annealed Langevin sampling of joint positions; score: the window denoiser's
// annealed sampling (score_fill with nothing known but a given start frame); for both the skeleton
// is then fitted to the joints by denoise (its priors and weights).
enum class Sampler { Integrator, Langevin, Score };
Sampler parse_sampler(const std::string& name);  // throws nrmf::Error on another name

struct GenerateOptions {
  Sampler sampler = Sampler::Integrator;
  LangevinOptions langevin;
  // The score sampler: the reverse-time SDE from sigma_start around the start pose, its fresh
  // noise scaled by renoise at the first level (falling to 1 at the last), then a deterministic
  // polish by the denoising rule from score_polish to 1 cm (0: none). Chosen on the disjoint
  // tuning part (16 motions; docs/method.md): sigma_start 0.15, 0.3, 0.5, 1 m gave FID 0.289, 0.224,
  // 0.208, 0.151 (the denoiser trained to 15 cm; its Wiener part carries the larger levels) at
  // 0.41x the data's variance; renoise 1.7 and 2.2 raised the variance to 0.89x and 1.38x and the
  // joint acceleration to 2x and 2.7x the data's, which the polish at 5 cm takes back to 1.1x.
  ScoreFillOptions score = [] {
    ScoreFillOptions s;
    s.rule = ScoreFillOptions::Rule::ReverseSde;
    s.levels = 100, s.sigma_start = 1.0, s.sigma_end = 0.01, s.renoise = 2.0;
    return s;
  }();
  double score_polish = 0.05;
  int score_polish_passes = 3;
  double langevin_fit_smooth = 12;  // the skeleton fit's smoothness weight (denoise's w_smooth)
  // Each default's sweep: results/generate/tuning.md.
  // A random start pose drawn from the model's rotation prior, its spread scaled by
  // start_prior_scale (the best FID at which the projection still beats the unprojected rollout),
  // then projected; false, or a model without a prior: random rotations of start_angle around a
  // standing pose with the arms down.
  bool start_from_prior = true;
  double start_prior_scale = 0.5;
  double start_angle = 0.3;  // rad, per-joint angle of the random start rotations
  double start_speed = 1.0;  // rad/s, per-joint random start velocity (faster starts raised FID)
  bool project = true;       // false: the integrator without projection (a baseline)
  // A given start state instead of a random one (e.g. a frame of a real motion): the 21 modelled
  // joints' rotations and body-frame velocities (rad/s), and the root's rotation and position,
  // which the rollout holds. Empty: a random plausible start.
  std::vector<Quatd> start_theta;
  std::vector<Eigen::Vector3d> start_omega;
  Quatd start_root_rotation = Quatd::identity();
  Eigen::Vector3d start_root = Eigen::Vector3d(0, 0.95, 0);
  // The fields model the 21 non-root joints only; what keeps a rollout standing (grounding.hpp).
  double max_tilt = 0.35;   // rad (20 deg), the torso's largest lean from upright; <= 0: no limit
  double min_leg = 0.85;    // the supporting leg reaches this share of its length below the pelvis; <= 0: no limit
  double stand_rate = 0.2;  // per step, how far a folded supporting leg turns towards straight
  bool ground = true;       // false: the root held at start_root, as the fields alone would leave it
  GroundOptions ground_options;
  // The rollout stops each joint at the pose set's boundary with the integrator's full pose step:
  // without the stop the velocity pushed joints out every step and the projection pulled them back.
  IntegratorOptions integrator = [] {
    IntegratorOptions io;
    io.stop_at_pose_boundary = true;
    return io;
  }();
};

// The model gives the skeleton; the fields are its fields on some backend. Throws nrmf::Error when
// a given start state does not hold 21 rotations and 21 velocities.
Motion generate_motion(const Model& model, const FieldSet& fields, int frames, uint64_t seed, const GenerateOptions& o);
// `nrmf generate`'s K motions (the CLI's and the Python module's): motion k has the seed
// seed * 1000003 + k and, with a start motion, continues its frame k (F - 2) / K. progress(k + 1)
// follows each motion when set.
std::vector<Motion> generate_motions(const Model& model, const FieldSet& fields, int frames, int count, uint64_t seed, const Motion* from,
                                     const std::function<void(int done)>& progress = {}, Sampler sampler = Sampler::Integrator);
// The start state of frame t (0 <= t < frames - 1) of a motion, as GenerateOptions takes it.
void start_from_frame(const Motion& m, int t, GenerateOptions& o);

}  // namespace nrmf::tto
