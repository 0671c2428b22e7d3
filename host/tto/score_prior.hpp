// The window denoiser as a prior for the registry (prior.hpp; docs/method.md "Trajectory fields:
// the score model"): the optimised joints pulled toward the denoiser's output on the current
// motion, its noise level annealed.
#pragma once

#include <memory>

#include "host/tto/prior.hpp"

namespace nrmf::tto {

std::unique_ptr<Prior> make_score_prior(const PriorTask& t, const PriorOptions& o);
// Whether the options switch the score prior on and the model has what it needs (denoise also
// starts from the denoiser's filter then).
bool score_prior_on(const Model& model, const PriorOptions& o);

}  // namespace nrmf::tto
