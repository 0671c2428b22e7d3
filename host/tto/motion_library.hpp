// Motion matching for in-betweening gaps (issue 14; experiments/gap_priors.py measured it): a
// library of joint-position clips, and a gap's fill as LERP of the joints plus a weighted mean of
// the residuals of the library windows whose known frames lie nearest, each window in its own
// canonical frame.
#pragma once

#include <Eigen/Core>
#include <map>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

namespace nrmf::tto {

// The candidate windows of one shape (context frames, gap length) of a library: their known frames
// whitened by the principal components of the windows (kLibraryComponents), the search space.
struct LibraryWindows {
  std::vector<std::pair<int, int>> at;  // (clip, start) per window
  Eigen::VectorXf mean;                 // of the known frames' coordinates
  Eigen::MatrixXf whiten;               // coordinates -> whitened components
  Eigen::MatrixXf features;             // components x windows
};
constexpr int kLibraryComponents = 60;

struct MotionLibrary {
  explicit MotionLibrary(std::vector<std::vector<Eigen::Vector3d>> c = {}, int s = 3) : clips(std::move(c)), stride(s) {}
  std::vector<std::vector<Eigen::Vector3d>> clips;  // each T x 22 joint positions, at the motion's fps
  int stride = 3;                                   // candidate windows start every stride frames
  bool empty() const { return clips.empty(); }
  // The windows of a shape, built on first use and kept (clips and stride must not change after).
  const LibraryWindows& windows(int context, int gap) const;

 private:
  mutable std::mutex mutex_;
  mutable std::map<std::pair<int, int>, std::unique_ptr<LibraryWindows>> shapes_;
};

// Frames [start, end) of p (T x 22) filled from the `context` known frames before start (fewer
// when the motion has fewer) and frame end. Every library window of context + gap + 1 frames is
// taken to the canonical frame of its last context frame (pelvis at the origin, hips turned to +x
// about +y) and compared on the known frames in whitened principal components; of the k nearest,
// window i weighs exp(-(d_i - d_0) / (spread d_0)), d_0 the nearest's squared distance. The fill
// is LERP of the joints between frame start - 1 and end plus the weighted mean of each window's
// gap minus its own LERP. (end - start) x 22 positions; empty when no library clip holds a whole
// window. Needs 1 <= start < end < T.
std::vector<Eigen::Vector3d> library_fill(const MotionLibrary& library, const std::vector<Eigen::Vector3d>& p, int T, int start, int end,
                                          int context, int k, double spread);

}  // namespace nrmf::tto
