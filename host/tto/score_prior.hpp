// The window denoiser as a prior for the registry (prior.hpp; docs/method.md "Trajectory fields:
// the score model"): the optimised joints pulled toward the denoiser's output on the current
// motion, its noise level annealed.
#pragma once

#include <memory>

#include "host/tto/prior.hpp"

namespace nrmf::tto {

std::unique_ptr<Prior> make_score_prior(const PriorTask& t, const PriorOptions& o);

}  // namespace nrmf::tto
