// The learned fields' priors for the registry (prior.hpp): pose, velocity, acceleration; and the
// pose field's last projection of a task's output, which the pose prior runs after the stages.
#pragma once

#include <memory>
#include <optional>

#include "host/tto/prior.hpp"

namespace nrmf::tto {

std::unique_ptr<Prior> make_pose_prior(const PriorTask& t, const PriorOptions& o);
std::unique_ptr<Prior> make_velocity_prior(const PriorTask& t, const PriorOptions& o);
std::unique_ptr<Prior> make_acceleration_prior(const PriorTask& t, const PriorOptions& o);

// Every frame's pose projected in the joints' metric (kernels/projection/metric_projection.hpp),
// reported as the stage "pose projection in the joints' metric": energies are the mean pose f
// before and after, iterations the most any frame took, and it converged when no frame was
// stopped by the iteration cap above the tolerance. Nothing, and no report, when
// o.max_iterations is 0. Hidden joints count in the metric as seen ones: left free, they moved
// frame by frame and doubled the partial experiment's Acc Err.
std::optional<StageReport> project_output_poses(const FieldSet& fields, Variables& v, const MetricProjectionOptions& o);

}  // namespace nrmf::tto
