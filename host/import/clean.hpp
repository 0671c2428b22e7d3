// Frame hygiene on import (DESIGN §3, data README): synthetic T-pose first frames and all-zero
// dropout frames are dropped; frozen stretches (identical consecutive frames) are reported.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "host/io/bvh.hpp"

namespace nrmf {

struct FrameRange {
  int first = 0, last = 0;  // inclusive
};

struct FrameSelection {
  std::vector<int> keep;           // source frames that carry real motion, increasing
  std::vector<int> synthetic;      // dropped: synthetic rest-pose first frame
  std::vector<int> dropout;        // dropped: every channel exactly zero
  std::vector<FrameRange> frozen;  // kept, but reported: runs of >= kMinFrozenRun identical frames
};

constexpr int kMinFrozenRun = 3;

// `pelvis` is the source joint of the canonical root; rotations of it and its ancestors are not
// considered when deciding whether frame 0 is a synthetic rest pose.
FrameSelection select_frames(const bvh::File& f, int pelvis);

}  // namespace nrmf
