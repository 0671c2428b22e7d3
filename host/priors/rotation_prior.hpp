// The rotation prior of the unseen rotations (kernels/priors/rotation_prior.hpp): per joint,
// the mean local rotation of the training states and the covariance of Log(mean^-1 q) about it,
// with its HDF5 group /rotation_prior in the model file (docs/model-format.md).
#pragma once

#include <string>

#include "host/dataset/dataset.hpp"
#include "host/io/hdf5_file.hpp"
#include "kernels/priors/rotation_prior.hpp"

namespace nrmf {

// floor_rad: added to every covariance's diagonal (squared), so that a joint the data never
// turns about some axis (a knee's twist) still has a finite weight. correlation: the factor on the
// joint covariance's blocks between joints (RotationPrior::joint_covariance; 0: none), shrinking
// it toward independent joints. On the 24 validation denoise windows 0 (independent), 0.3, 0.5,
// 0.8, 1 gave 14.5, 13.6, 13.2, 14.5, 14.1 deg over the joints with a child: pooled over the
// data's sources, the full correlations overreach (neck and head got worse).
constexpr double kRotationPriorFloor = 4.5 * 3.14159265358979323846 / 180.0;
constexpr double kRotationPriorCorrelation = 0.5;
RotationPrior estimate_rotation_prior(const StateSet& states, double correlation = kRotationPriorCorrelation,
                                      double floor_rad = kRotationPriorFloor);

void write_rotation_prior(h5::File& h, const RotationPrior& p);
// Validates shapes, finiteness and positive definiteness; errors name `what` (the file).
RotationPrior read_rotation_prior(const h5::File& h, const std::string& what);

}  // namespace nrmf
