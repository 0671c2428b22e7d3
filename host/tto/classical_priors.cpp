// The priors estimated in closed form from the training trials (prior.hpp; DESIGN §8): the
// rotation Gaussian (a fit within the fibre after the start, and an energy), the window PPCA over
// joint positions and the motion library's fill of an in-betweening gap.
#include "host/tto/classical_priors.hpp"

#include <algorithm>
#include <optional>

#include "host/tto/library_fill.hpp"
#include "host/tto/reframed_windows.hpp"
#include "kernels/projection/fibre_prior_fit.hpp"
#include "kernels/priors/window_prior_evaluator.hpp"

namespace nrmf::tto {

namespace {

class RotationPriorTerm final : public Prior {
 public:
  RotationPriorTerm(const PriorTask& t, const PriorOptions& o) : prior_(t.model.rotation_prior), fps_(t.model.fps), o_(o) {}
  const char* name() const override { return "rotation"; }
  void fit_start(Variables& v, std::vector<StageReport>& reports) override {
    if (auto s = fit_unseen_rotations(prior_, v, o_.rotation_fit_iterations, o_.rotation_smoothing / fps_, o_.rotation_fit_tolerance))
      reports.push_back(*s);
  }
  double rotations(const Variables& v, Gradient* g, RotationContext&) override {
    return rotation_prior_energy(prior_, v, o_.weights.rotation, g);
  }

 private:
  const RotationPrior& prior_;
  double fps_;
  PriorOptions o_;
};

// The window PPCA's cost over the stage's reframed windows (reframed_windows.hpp).
class WindowPriorTerm final : public Prior {
 public:
  WindowPriorTerm(const PriorTask& t, const PriorOptions& o)
      : evaluator_(t.model.window_prior),
        windows_(t.model.window_prior.length, t.model.window_prior.joints, o.window_stride, o.window_reframe, t.window_first,
                 t.window_last),
        w_(t.window_weight.value_or(o.weights.window)) {}
  const char* name() const override { return "window"; }
  void begin_stage(const Variables& v) override { windows_.take(v); }
  void before_step(const Variables& v, int it, int) override { windows_.before_step(v, it); }
  bool on_positions() const override { return true; }
  double positions(PositionTerms& p) override { return p.window_prior(evaluator_, windows_.windows(), w_); }

 private:
  WindowPriorEvaluator evaluator_;
  ReframedWindows windows_;
  double w_;
};

// Every gap joint pulled to library_fill's position, w / 2 |p - fill|^2; the known frames of the
// optimised window are not pulled.
class LibraryPrior final : public Prior {
 public:
  LibraryPrior(const PriorTask& t, std::vector<Eigen::Vector3d> fill, double w)
      : fill_(std::move(fill)), w_(w), start_(t.gap_start - t.optimised_from), end_(t.gap_end - t.optimised_from) {}
  const char* name() const override { return "library"; }
  void begin_stage(const Variables& v) override {
    if (!target_.empty()) return;
    const int J = v.base.size();
    target_.assign(size_t(v.frames) * J, Eigen::Vector3d::Zero());
    mask_.assign(target_.size(), 0.0);
    for (int t = start_; t < end_; ++t)
      for (int i = 0; i < J; ++i) {
        target_[size_t(t) * J + i] = fill_[size_t(t - start_) * J + i];
        mask_[size_t(t) * J + i] = 1.0;
      }
  }
  bool on_positions() const override { return true; }
  double positions(PositionTerms& p) override { return p.joints(target_, mask_, w_); }

 private:
  std::vector<Eigen::Vector3d> fill_, target_;
  std::vector<double> mask_;
  double w_;
  int start_, end_;
};

}  // namespace

std::optional<StageReport> fit_unseen_rotations(const RotationPrior& prior, Variables& v, int iterations, double smoothing,
                                                double tolerance) {
  if (iterations <= 0 || prior.empty()) return std::nullopt;
  const FibrePriorFitResult r =
      fit_fibre_to_prior(v.skeleton(), v.rot.data(), v.frames, prior, FibrePriorFitOptions{iterations, smoothing, tolerance});
  StageReport s{"rotation prior fit"};
  s.iterations = r.accepted_steps;
  s.energy_start = r.initial_cost, s.energy_end = r.final_cost;
  s.last_relative_change = (r.initial_cost - r.final_cost) / std::max(r.initial_cost, 1e-12);
  s.converged = r.converged;
  return s;
}

bool window_prior_on(const Model& model, const PriorOptions& o) {
  return o.use.has("window") && !model.window_prior.empty() && o.weights.window > 0 && o.window_stride > 0;
}

std::unique_ptr<Prior> make_rotation_prior(const PriorTask& t, const PriorOptions& o) {
  if (t.model.rotation_prior.empty() || (o.weights.rotation == 0 && o.rotation_fit_iterations <= 0)) return nullptr;
  return std::make_unique<RotationPriorTerm>(t, o);
}

std::unique_ptr<Prior> make_window_prior(const PriorTask& t, const PriorOptions& o) {
  if (!window_prior_on(t.model, o) || t.window_weight.value_or(o.weights.window) <= 0) return nullptr;
  return std::make_unique<WindowPriorTerm>(t, o);
}

std::unique_ptr<Prior> make_library_prior(const PriorTask& t, const PriorOptions& o) {
  const MotionLibrary* library = o.library ? o.library : t.model.motion_library.get();
  if (!t.known || !library || o.weights.library <= 0 || library->empty()) return nullptr;
  const LibraryFill fill = library_fill(*library, t.known->joint_positions(), t.known->frames, t.gap_start, t.gap_end,
                                        {t.gap_context, o.library_k, o.library_spread, o.library_tension, o.library_reach});
  if (fill.positions.empty()) return nullptr;
  return std::make_unique<LibraryPrior>(t, fill.positions, o.weights.library);
}

}  // namespace nrmf::tto
