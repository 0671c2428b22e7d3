// The trajectory prior (trajectory_prior.hpp): windows every stride frames that hold a frame of
// [window_first, window_last), in the canonical frame they had when last taken; each window's
// weight w stride / length, so that every frame carries about w, times an annealing factor that
// grows geometrically to 1 over the stage (the released code's sigma annealing).
#include "host/tto/trajectory_prior.hpp"

#include <cmath>

namespace nrmf::tto {

namespace {

class TrajectoryPrior final : public Prior {
 public:
  TrajectoryPrior(const PriorTask& t, const PriorOptions& o)
      : field_(t.model.trajectory),
        evaluator_(t.model.trajectory, t.fields.trajectory.get()),
        fps_(t.model.fps),
        w_(o.weights.trajectory * o.trajectory_stride / t.model.trajectory.length),
        anneal_(o.trajectory_anneal),
        stride_(o.trajectory_stride),
        every_(o.trajectory_reframe),
        first_(t.window_first),
        last_(t.window_last) {}
  const char* name() const override { return "trajectory"; }
  void begin_stage(const Variables& v) override { reframe(v); }
  void before_step(const Variables& v, int it, int iterations) override {
    if (every_ > 0 && it > 0 && it % every_ == 0) reframe(v);
    const double progress = iterations > 1 ? double(it) / (iterations - 1) : 1.0;
    scale_ = anneal_ > 0 ? std::pow(anneal_, progress - 1.0) : 1.0;
  }
  bool on_positions() const override { return true; }
  double positions(PositionTerms& p) override { return p.trajectory(evaluator_, windows_, w_ * scale_); }

 private:
  void reframe(const Variables& v) {
    const std::vector<Eigen::Vector3d> p = to_motion(v, fps_).joint_positions();
    windows_.clear();
    for (const WindowFrame& f : trajectory_windows(field_, p.data(), v.frames, stride_))
      if (f.start < last_ && f.start + field_.length > first_) windows_.push_back(f);
  }
  const TrajectoryField& field_;
  TrajectoryFieldEvaluator evaluator_;
  double fps_, w_, anneal_, scale_ = 1;
  int stride_, every_, first_, last_;
  std::vector<WindowFrame> windows_;
};

}  // namespace

std::unique_ptr<Prior> make_trajectory_prior(const PriorTask& t, const PriorOptions& o) {
  if (t.model.trajectory.empty() || !t.fields.trajectory || o.weights.trajectory <= 0 || o.trajectory_stride < 1) return nullptr;
  return std::make_unique<TrajectoryPrior>(t, o);
}

}  // namespace nrmf::tto
