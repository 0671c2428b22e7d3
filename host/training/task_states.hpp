// Hard negatives for field training (docs/field-targets.md "Task states"): states the
// test-time optimisation wrote on training clips (experiments/mine_task_states.py), read from an
// HDF5 file as samples of each field whose exact targets are then found like the noisy ones'.
#pragma once

#include <string>

#include "host/training/targets.hpp"

namespace nrmf {

// theta (n, 21, 4), omega (n, 21, 3) in rad/s and acc (n, 21, 3) in rad/s^2, all finite, the
// quaternions of unit norm. Stored canonicalised (docs/field-targets.md: hemisphere w >= 0).
struct TaskStates {
  long n = 0;
  std::vector<Quatd> theta;
  std::vector<Eigen::Vector3d> omega, acc;
};

// Throws Error (one line naming the file and the dataset) on a missing file, a wrong shape, a
// non-finite value or a quaternion that is not unit.
TaskStates read_task_states(const std::string& path);
void append_task_states(TaskStates& to, const TaskStates& from);

// The states as samples of one field: the pose field sees theta, the velocity field (theta,
// omega), the acceleration field all three. Their sources are not rows of D (the targets search
// D alone) and their scale is kTaskStateScale, so a cache tells them from the noisy samples.
inline constexpr float kTaskStateScale = -1.0f;
SampleSet task_state_samples(const TaskStates& t, FieldKind kind);

}  // namespace nrmf
