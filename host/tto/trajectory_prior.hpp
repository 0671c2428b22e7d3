// The trajectory field as a prior for the registry (prior.hpp; docs/method.md "Trajectory
// fields"): its squared distance over windows of the optimised frames, its weight annealed.
#pragma once

#include <memory>

#include "host/tto/prior.hpp"

namespace nrmf::tto {

std::unique_ptr<Prior> make_trajectory_prior(const PriorTask& t, const PriorOptions& o);

}  // namespace nrmf::tto
