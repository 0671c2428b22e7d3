// The tasks' shared initialisation (DESIGN §8 recipe): median bone lengths, per-frame
// Levenberg-Marquardt IK on the FK Jacobian, and foot contacts of the initial motion (denoise and
// fit2d start here).
#pragma once

#include <optional>
#include <vector>

#include "host/tto/energies.hpp"
#include "host/tto/stage_report.hpp"
#include "kernels/projection/fibre_prior_fit.hpp"
#include "kernels/projection/fibre_projection.hpp"
#include "kernels/projection/metric_projection.hpp"
#include "kernels/projection/field_set.hpp"

namespace nrmf::tto {

// The shared initialisation: bones (and, with fit_rest, the rest directions of fit_rest_directions)
// from the smoothed joints, then per-frame IK to them. debias_bones: the noise the smoothing
// leaves (bone_noise_variance times smoothing_noise_gain) is taken off the squared bone lengths. With a visibility mask (T x 22, may be
// empty) only seen joints are smoothed, measured and fitted. Given bones are held with the base's
// directions as they are.
Variables initialise_from_joints(const Skeleton& base, const std::vector<Eigen::Vector3d>& y, int frames, double sigma, int ik_iterations,
                                 const std::vector<double>& visibility = {}, const std::vector<double>& bones = {},
                                 const std::vector<Eigen::Vector3d>& warm_root = {}, const std::vector<Quatd>& warm_rot = {},
                                 bool fit_rest = false, bool debias_bones = false);

// Contact weights (frames x 4, kFootJoints) and the floor height of a motion's joints (Y up).
std::vector<double> foot_contacts(const std::vector<Eigen::Vector3d>& joints, int frames, double fps, double& floor);

// Bone lengths as medians over frames of the distances between each joint and its parent; over
// the frames where both are seen when a mask is given, the base skeleton's length where never.
// noise: the variance E|n|^2 the joints' noise adds to each squared bone vector, taken off the
// median square (a bone measured between noisy points is long: CMU's collars, which sit on
// spine3, measure 3-4 cm at 4 cm noise after smoothing).
std::vector<double> median_bone_lengths(const Skeleton& s, const std::vector<Eigen::Vector3d>& y, int frames,
                                        const std::vector<double>& visibility = {}, double noise = 0);

// The variance per coordinate of the white noise in the raw joints' bone vectors (joint minus
// parent: noise common to a frame's joints, a depth error, cancels), from their second
// differences over time, robustly by the median over bones, frames and coordinates; a motion's
// own accelerations add millimetres at 30 fps against centimetres of noise. Seen pairs only.
double bone_noise_variance(const Skeleton& s, const std::vector<Eigen::Vector3d>& y, int frames,
                           const std::vector<double>& visibility = {});
// The variance per coordinate of the joints' own white noise: half the bone vectors' (a bone is
// the difference of two independently noisy joints).
double joint_noise_variance(const Skeleton& s, const std::vector<Eigen::Vector3d>& y, int frames,
                            const std::vector<double>& visibility = {});
// Sum of the squared weights of masked_gaussian_smooth's kernel (normalised): the share of a white
// noise's variance that survives the smoothing.
double smoothing_noise_gain(double sigma);
// What the noise adds to a squared bone vector after masked_gaussian_smooth by sigma (the `noise`
// of median_bone_lengths): bone_noise_variance times smoothing_noise_gain, in 3 coordinates.
double smoothed_bone_noise(const Skeleton& s, const std::vector<Eigen::Vector3d>& y, int frames, const std::vector<double>& visibility,
                           double sigma);

// The rest directions a clip's joints imply (issue 14): a joint with several children (pelvis,
// spine3) holds them in a rigid configuration that differs between capture skeletons (Bandai's
// hips sit 37 deg higher than the canonical rest's), and no rotation can make the canonical
// configuration reach such joints: fitting clean Bandai joints left 11 mm of MPJPE. Per such
// joint: per frame the rotation that best carries the current configuration onto the measured
// child vectors (Kabsch), the measured vectors brought back through it and averaged, repeated;
// the result turned as a whole to the canonical directions (so rotations keep the canonical
// convention). Other joints keep the base's directions; children shorter than 1 cm too.
Skeleton fit_rest_directions(const Skeleton& base, const std::vector<Eigen::Vector3d>& y, int frames,
                             const std::vector<double>& visibility = {});

// The rotations positions cannot see, set by the pose field within the position-preserving fibre
// (kernels/projection/fibre_projection.hpp): `iterations` Newton iterations (0: nothing) after a
// clip-wide search over `grid` angles (0: none).
void project_unseen_rotations(const FieldSet& fields, Variables& v, int iterations, int grid);
// The same rotations fitted to the model's rotation prior over the clip (fit_fibre_to_prior,
// smoothing in rad per frame), reported as the stage "rotation prior fit" (its iterations are the
// accepted steps); nothing, and no report, when the model carries none or iterations is 0.
// tolerance: FibrePriorFitOptions::function_tolerance.
std::optional<StageReport> fit_unseen_rotations(const RotationPrior& prior, Variables& v, int iterations, double smoothing,
                                                double tolerance);

// The last step of denoise and fit2d: every frame's pose projected in the joints' metric
// (kernels/projection/metric_projection.hpp), reported as the stage "pose projection in the joints'
// metric": energies are the mean pose f before and after, iterations the most any frame took, and
// it converged when no frame was stopped by the iteration cap above the tolerance. Nothing, and
// no report, when o.max_iterations is 0. Hidden joints (denoise --visibility) count in the metric
// as seen ones: left free (weight 0), they moved frame by frame and doubled the partial
// experiment's Acc Err (4.8 -> 11.7 m/s^2) for 18 mm on the hidden joints; at 0.1 or 0.3 the
// changes were within a few mm and 0.2 m/s^2 either way.
std::optional<StageReport> project_output_poses(const FieldSet& fields, Variables& v, const MetricProjectionOptions& o);

}  // namespace nrmf::tto
