// The score prior (score_prior.hpp): regularisation by denoising. Every score_every steps the
// window denoiser D filters the current motion's joints at noise sigma (windows every
// score_stride frames, averaged), and the energy w/2 |p - D(p)|^2 over the frames of
// [window_first, window_last) pulls toward it with w = score (noise / sigma)^2: its gradient
// w (p - D(p)) is the negative score (D(p) - p) / sigma^2 scaled as the data term |p - y|^2 / 2
// is, by the data's noise variance (the task's measure of it, else score_sigma_start). Sigma falls
// geometrically over each stage from score_sigma_start to score_sigma_end, as the released code
// anneals its noise level.
#include "host/tto/score_prior.hpp"

#include <algorithm>
#include <cmath>

#include "kernels/priors/window_denoiser.hpp"

namespace nrmf::tto {

namespace {

class ScorePrior final : public Prior {
 public:
  ScorePrior(const PriorTask& t, const PriorOptions& o)
      : denoiser_(t.model.window_denoiser),
        prior_(t.model.window_prior),
        first_(t.window_first),
        last_(t.window_last),
        noise_(t.noise_sigma.value_or(o.score_sigma_start)),
        visibility_(t.visibility),
        o_(o) {}
  const char* name() const override { return "score"; }
  void begin_stage(const Variables& v) override { refresh(v, o_.score_sigma_start); }
  void before_step(const Variables& v, int it, int iterations) override {
    if (it == 0 || o_.score_every <= 0 || it % o_.score_every != 0) return;
    const double progress = iterations > 1 ? double(it) / (iterations - 1) : 1.0;
    refresh(v, std::exp(std::log(o_.score_sigma_start) + progress * (std::log(o_.score_sigma_end) - std::log(o_.score_sigma_start))));
  }
  bool on_positions() const override { return true; }
  double positions(PositionTerms& p) override {
    if (target_.empty()) return 0.0;
    const double r = noise_ / sigma_;
    return p.prior_joints(target_, mask_, o_.weights.score * r * r);
  }

 private:
  void refresh(const Variables& v, double sigma) {
    sigma_ = sigma;
    const std::vector<Eigen::Vector3d> p = prior_positions(v);
    if (v.frames < prior_.length) return;
    target_ = window_denoiser_filter(denoiser_, prior_, p, p, v.frames, sigma, o_.score_stride);
    const int J = prior_.joints;
    mask_.assign(size_t(v.frames) * J, 0.0);
    for (int t = std::max(0, first_); t < std::min(v.frames, last_); ++t) std::fill_n(mask_.begin() + size_t(t) * J, J, 1.0);
    // Where joints are hidden the pull is on those alone: through windows that hold the hidden
    // joints' guesses the denoiser's seen joints are worse than their data (on the disjoint tuning
    // part, pulling every joint cost the seen ones 1.8 mm below 0.9 m hidden).
    if (visibility_ && visibility_->size() == mask_.size())
      for (size_t k = 0; k < mask_.size(); ++k) mask_[k] *= (*visibility_)[k] > 0 ? 0.0 : 1.0;
  }
  const WindowDenoiser& denoiser_;
  const WindowPrior& prior_;
  int first_, last_;
  double noise_;
  const std::vector<double>* visibility_;
  const PriorOptions& o_;
  std::vector<Eigen::Vector3d> target_;
  std::vector<double> mask_;
  double sigma_ = 1;
};

}  // namespace

bool score_prior_on(const Model& model, const PriorOptions& o) {
  return o.use.has("score") && o.weights.score > 0 && !model.window_denoiser.empty() && !model.window_prior.empty();
}

std::unique_ptr<Prior> make_score_prior(const PriorTask& t, const PriorOptions& o) {
  if (!score_prior_on(t.model, o) || o.score_stride < 1) return nullptr;
  return std::make_unique<ScorePrior>(t, o);
}

}  // namespace nrmf::tto
