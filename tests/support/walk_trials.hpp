// Trials of synthetic walks (host/motion/synthetic.hpp) for the tests of what learns from trials:
// one walk of each length, every frame unfrozen, all in the training part.
#pragma once

#include <vector>

#include "host/dataset/dataset.hpp"
#include "host/motion/synthetic.hpp"

namespace nrmf::test {

inline std::vector<Trial> walk_trials(const std::vector<int>& frames) {
  std::vector<Trial> trials(frames.size());
  for (size_t k = 0; k < trials.size(); ++k) {
    trials[k].imported.motion = synthetic_walk(frames[k]);
    trials[k].frozen.assign(size_t(frames[k]), false);
  }
  return trials;
}

}  // namespace nrmf::test
