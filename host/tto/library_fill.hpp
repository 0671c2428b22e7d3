// Motion matching for in-betweening gaps (experiments/gap_priors.py measured it): a
// gap's fill from a motion library (host/priors/motion_library) as a base through the known frames
// plus a weighted mean of the residuals of the library windows whose known frames lie nearest,
// each window in its own canonical frame.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "host/priors/motion_library.hpp"

namespace nrmf::tto {

// Frames [start, end) of p (T x 22) filled from the `context` known frames before start (fewer
// when the motion has fewer) and frame end. Every library window of context + gap + 1 frames is
// taken to the canonical frame of its last context frame (pelvis at the origin, hips turned to +x
// about +y) and compared on the known frames in whitened principal components; of the k nearest,
// window i weighs exp(-(d_i - d_0) / (spread d_0)), d_0 the nearest's squared distance. The fill
// is the gap's base plus the weighted mean of each window's gap minus its own base: the base is
// what squared second differences through the last two context frames and frame end, plus
// `tension` times squared first differences, make of the gap (LERP with one context frame). So a
// library that matches nothing leaves about the smoothness term's own fill. (end - start) x 22
// positions; empty when no library clip holds a whole window. Needs 1 <= start < end < T.
std::vector<Eigen::Vector3d> library_fill(const MotionLibrary& library, const std::vector<Eigen::Vector3d>& p, int T, int start, int end,
                                          int context, int k, double spread, double tension);

}  // namespace nrmf::tto
