// Motion matching for in-betweening gaps (issue 14; experiments/gap_priors.py measured it): a
// library of joint-position clips, and a gap's fill as LERP of the joints plus the mean residual
// of the K library windows whose known frames lie nearest, each window in its own canonical frame.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace nrmf::tto {

struct MotionLibrary {
  std::vector<std::vector<Eigen::Vector3d>> clips;  // each T x 22 joint positions, at the motion's fps
  int stride = 3;                                   // candidate windows start every stride frames
  bool empty() const { return clips.empty(); }
};

// Frames [start, end) of p (T x 22) filled from the `context` known frames before start (fewer
// when the motion has fewer) and frame end: a candidate window of context + gap + 1 frames is
// compared on those known frames by the squared distance of its joints, every window taken to the
// canonical frame of its last context frame (pelvis at the origin, hips turned to +x about +y);
// the fill is LERP of the joints between frame start - 1 and end plus the mean over the k nearest
// of each one's gap minus its own LERP. (end - start) x 22 positions; empty when no library clip
// holds a whole window. Needs 1 <= start < end < T.
std::vector<Eigen::Vector3d> library_fill(const MotionLibrary& library, const std::vector<Eigen::Vector3d>& p, int T, int start, int end,
                                          int context, int k);

}  // namespace nrmf::tto
