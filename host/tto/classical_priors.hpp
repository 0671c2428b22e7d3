// The closed-form priors' entries for the registry (prior.hpp): rotation, window, library; and
// the rotation Gaussian's fit within the fibre, which the rotation prior runs after the start.
#pragma once

#include <memory>
#include <optional>

#include "host/tto/prior.hpp"

namespace nrmf::tto {

std::unique_ptr<Prior> make_rotation_prior(const PriorTask& t, const PriorOptions& o);
std::unique_ptr<Prior> make_window_prior(const PriorTask& t, const PriorOptions& o);
std::unique_ptr<Prior> make_library_prior(const PriorTask& t, const PriorOptions& o);

// Whether the window prior would take part: switched on, in the model, a positive weight and stride.
bool window_prior_on(const Model& model, const PriorOptions& o);

// The rotations positions cannot see fitted to the model's rotation prior over the clip
// (fit_fibre_to_prior, smoothing in rad per frame), reported as the stage "rotation prior fit"
// (its iterations are the accepted steps); nothing, and no report, when the model carries none or
// iterations is 0. tolerance: FibrePriorFitOptions::function_tolerance.
std::optional<StageReport> fit_unseen_rotations(const RotationPrior& prior, Variables& v, int iterations, double smoothing,
                                                double tolerance);

}  // namespace nrmf::tto
