// Motion matching for in-betweening gaps (experiments/gap_priors.py measured it): a
// gap's fill from a motion library (host/priors/motion_library) as a base through the known frames
// plus a weighted mean of the residuals of the library windows whose known frames lie nearest,
// each window in its own canonical frame.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "host/priors/motion_library.hpp"

namespace nrmf::tto {

struct LibraryFillOptions {
  int context = 10;  // known frames before the gap that the search compares (fewer when the motion has fewer)
  int k = 64;        // nearest windows averaged
  double spread = 0.4, tension = 0.03;
  // How far from every library window a query may lie before its fill falls back to the base:
  // the residuals weigh exp(-nearest / reach) (0: always 1, no fallback).
  double reach = 0;
};

struct LibraryFill {
  std::vector<Eigen::Vector3d> positions;  // (end - start) x 22; empty when no library clip holds a whole window
  double nearest = 0;                      // the nearest window's squared whitened distance per component
  double blend = 1;                        // the residuals' weight (LibraryFillOptions::reach)
};

// Frames [start, end) of p (T x 22) filled from the `context` known frames before start and frame
// end. Every library window of context + gap + 1 frames is taken to the canonical frame of its
// last context frame (pelvis at the origin, hips turned to +x about +y) and compared on the known
// frames in whitened principal components; of the k nearest, window i weighs exp(-(d_i - d_0) /
// (spread d_0)), d_0 the nearest's squared distance. The fill is the gap's base plus `blend` times
// the weighted mean of each window's gap minus its own base: the base is what squared second
// differences through the last two context frames and frame end, plus `tension` times squared
// first differences, make of the gap (LERP with one context frame). So a library that matches
// nothing leaves about the smoothness term's own fill. Needs 1 <= start < end < T.
LibraryFill library_fill(const MotionLibrary& library, const std::vector<Eigen::Vector3d>& p, int T, int start, int end,
                         const LibraryFillOptions& o);

}  // namespace nrmf::tto
