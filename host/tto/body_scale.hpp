// The clip brought to the training subjects' size and back (docs/method.md "Body scale"): the
// windowed priors model joint positions in metres of the subjects they were trained on, and a
// larger body read as unlike them (results/denoise/body_scale_probe.md).
#pragma once

#include <vector>

#include "host/model/model.hpp"

namespace nrmf::tto {

// Pelvis to head along the spine plus the mean leg (hip to knee to ankle), from 22 bone lengths
// (bone j: joint j to its parent).
double height_chain(const std::vector<double>& bones);
// The model's training subjects' bone lengths: per bone the median over every 10th frame of the
// model's motion library; empty without a library. Computed once per library.
const std::vector<double>& training_bones(const Model& model);
// height_chain of training_bones; 0 without a library.
double training_height_chain(const Model& model);
// The body the windowed priors see (docs/method.md "The training body"): the training subject's
// (a motion library clip's median bones) nearest in proportions to `own` (bones over height
// chain, Euclidean), scaled so its legs (hip to knee to ankle) are those of `own`; empty (the
// priors see `own`) without a library or when that subject lies within kOwnBodyWithin.
constexpr double kOwnBodyWithin = 0.075;
std::vector<double> prior_bones(const Model& model, const std::vector<double>& own);
// training_height_chain / height_chain(bones), within [0.5, 2]; 1 when the model has no library.
double body_scale(const Model& model, const std::vector<double>& bones);

}  // namespace nrmf::tto
