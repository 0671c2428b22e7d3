// What every test-time optimisation task returns (DESIGN §1 tasks): the motion, its joints, the
// energies and stage reports (results as values), and where the time went.
#pragma once

#include <vector>

#include "host/motion/motion.hpp"
#include "host/tto/stage_report.hpp"

namespace nrmf::tto {

struct TaskResult {
  Motion motion;
  std::vector<Eigen::Vector3d> joints;  // T x 22
  double seconds_init = 0, seconds_stage1 = 0, seconds_stage2 = 0;
  double energy_initial = 0, energy_final = 0;
  std::vector<StageReport> stages;
};

}  // namespace nrmf::tto
