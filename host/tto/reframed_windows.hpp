// The windows a prior over windows of joints judges in a stage (DESIGN §8): every `stride` frames,
// those holding a frame of [first, last), each in the canonical frame the motion had when they were
// last taken, taken again every `every` iterations (0: at the stage's start only), on the prior
// body's joints (prior_positions). The window prior and the trajectory prior share it.
#pragma once

#include <vector>

#include "host/tto/variables.hpp"
#include "kernels/priors/window_prior.hpp"

namespace nrmf::tto {

class ReframedWindows {
 public:
  ReframedWindows(int length, int joints, int stride, int every, int first, int last)
      : length_(length), joints_(joints), stride_(stride), every_(every), first_(first), last_(last) {}
  void take(const Variables& v) {
    const std::vector<Eigen::Vector3d> p = prior_positions(v);
    windows_.clear();
    for (const WindowFrame& f : window_frames(length_, joints_, p.data(), v.frames, stride_))
      if (f.start < last_ && f.start + length_ > first_) windows_.push_back(f);
  }
  // Before step `it` of a stage: the frames again when it is their turn.
  void before_step(const Variables& v, int it) {
    if (every_ > 0 && it > 0 && it % every_ == 0) take(v);
  }
  const std::vector<WindowFrame>& windows() const { return windows_; }

 private:
  int length_, joints_, stride_, every_, first_, last_;
  std::vector<WindowFrame> windows_;
};

}  // namespace nrmf::tto
