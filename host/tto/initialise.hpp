// The tasks' shared initialisation (DESIGN §8 recipe): median bone lengths, per-frame
// Levenberg-Marquardt IK on the FK Jacobian, the clip's rest directions and foot contacts of the
// initial motion (denoise and fit2d start here).
#pragma once

#include <vector>

#include "host/tto/variables.hpp"

namespace nrmf::tto {

struct InitialiseOptions {
  double sigma = 4.0;              // frames of the Gaussian the joints are smoothed by first (0: raw)
  int ik_iterations = 15;          // Levenberg-Marquardt steps per frame (4x for a segment's first frame)
  std::vector<double> visibility;  // frames x 22 weights, 0 = hidden; empty: all seen
  std::vector<double> bones;       // fixed lengths (22), held with the base's directions; empty: measured
  // Warm start: the first frames' root and rotations (22 per frame), taken as given.
  std::vector<Eigen::Vector3d> warm_root;
  std::vector<Quatd> warm_rot;
  bool fit_rest = false;      // the rest directions of fit_rest_directions (with measured bones)
  bool debias_bones = false;  // the smoothing's leftover noise taken off the squared bone lengths
};

// The shared initialisation: bones (and, with fit_rest, the rest directions) from the smoothed
// joints, then per-frame IK to them. debias_bones: the noise the smoothing leaves
// (bone_noise_variance times smoothing_noise_gain) is taken off the squared bone lengths. With a
// visibility mask only seen joints are smoothed, measured and fitted.
Variables initialise_from_joints(const Skeleton& base, const std::vector<Eigen::Vector3d>& y, int frames, const InitialiseOptions& o);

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

// The rest directions a clip's joints imply: a joint with several children (pelvis,
// spine3) holds them in a rigid configuration that differs between capture skeletons (Bandai's
// hips sit 37 deg higher than the canonical rest's), and no rotation can make the canonical
// configuration reach such joints: fitting clean Bandai joints left 11 mm of MPJPE. Per such
// joint: per frame the rotation that best carries the current configuration onto the measured
// child vectors (Kabsch), the measured vectors brought back through it and averaged, repeated;
// the result turned as a whole to the canonical directions (so rotations keep the canonical
// convention). Other joints keep the base's directions; children shorter than 1 cm too.
Skeleton fit_rest_directions(const Skeleton& base, const std::vector<Eigen::Vector3d>& y, int frames,
                             const std::vector<double>& visibility = {});

}  // namespace nrmf::tto
