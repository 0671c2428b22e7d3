// The trajectory prior (trajectory_prior.hpp): windows every stride frames that hold a frame of
// [window_first, window_last), in the canonical frame they had when last taken; each window's
// weight w stride / length, so that every frame carries about w, times an annealing factor that
// grows geometrically to 1 over the stage (the released code's sigma annealing).
#include "host/tto/trajectory_prior.hpp"

#include <cmath>

#include "host/tto/reframed_windows.hpp"

namespace nrmf::tto {

namespace {

class TrajectoryPrior final : public Prior {
 public:
  TrajectoryPrior(const PriorTask& t, const PriorOptions& o)
      : evaluator_(t.model.trajectory, t.fields.trajectory.get()),
        windows_(t.model.trajectory.length, t.model.trajectory.joints(), o.trajectory_stride, o.trajectory_reframe, t.window_first,
                 t.window_last),
        w_(o.weights.trajectory * o.trajectory_stride / t.model.trajectory.length),
        anneal_(o.trajectory_anneal) {}
  const char* name() const override { return "trajectory"; }
  void begin_stage(const Variables& v) override { windows_.take(v); }
  void before_step(const Variables& v, int it, int iterations) override {
    windows_.before_step(v, it);
    const double progress = iterations > 1 ? double(it) / (iterations - 1) : 1.0;
    scale_ = anneal_ > 0 ? std::pow(anneal_, progress - 1.0) : 1.0;
  }
  bool on_positions() const override { return true; }
  double positions(PositionTerms& p) override { return p.trajectory(evaluator_, windows_.windows(), w_ * scale_); }

 private:
  TrajectoryFieldEvaluator evaluator_;
  ReframedWindows windows_;
  double w_, anneal_, scale_ = 1;
};

}  // namespace

std::unique_ptr<Prior> make_trajectory_prior(const PriorTask& t, const PriorOptions& o) {
  if (t.model.trajectory.empty() || !t.fields.trajectory || o.weights.trajectory <= 0 || o.trajectory_stride < 1) return nullptr;
  return std::make_unique<TrajectoryPrior>(t, o);
}

}  // namespace nrmf::tto
