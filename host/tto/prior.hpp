// One interface for every prior a task's energy can hold (DESIGN §8): the three learned fields,
// the rotation Gaussian, the window PPCA and the motion library are each a Prior with a name, a
// weight and the hooks a task calls around and inside its stages; a PriorSet runs them in order,
// and run_stage runs one Adam stage over a PriorSet.
#pragma once

#include <climits>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "host/model/model.hpp"
#include "host/tto/position_terms.hpp"
#include "host/tto/prior_energies.hpp"
#include "host/tto/prior_options.hpp"
#include "host/tto/stage_report.hpp"
#include "kernels/mlp/field_set.hpp"

namespace nrmf::tto {

// The first stage a prior takes part in. Two-stage tasks (denoise) make each frame plausible
// before the temporal fields judge the steps between frames; one-stage tasks run everything.
enum class PriorStage { First, Second };

// What a task tells its priors about itself when it makes them.
struct PriorTask {
  PriorTask(const Model& m, const FieldSet& f, bool with_scene = false) : model(m), fields(f), scene(with_scene) {}
  const Model& model;
  const FieldSet& fields;
  bool scene = false;  // a scene is in the energy: the last pose projection would not see it
  // The task's own window weight in place of PriorWeights::window (denoise: that weight times the
  // measured noise variance times stride / window length, a Gaussian posterior's weighting).
  std::optional<double> window_weight;
  // The data's noise level (m per coordinate) where the task measures it (denoise): the score
  // prior weighs the negative score against the data term by it.
  std::optional<double> noise_sigma;
  // Denoise with joints hidden: frames x joints weights, 0 = hidden (the score prior pulls those
  // alone; the seen ones have their data). Null: every joint seen.
  const std::vector<double>* visibility = nullptr;
  // The optimised frames [window_first, window_last) that priors over windows judge (in-betweening:
  // the gap inside its context); the rest are constants.
  int window_first = 0, window_last = INT_MAX;
  // In-betweening: the whole known motion, the gap [gap_start, gap_end), the context frames and
  // the first frame of the optimised window within the motion (the library matches the context).
  const Motion* known = nullptr;
  int gap_start = 0, gap_end = 0, gap_context = 0, optimised_from = 0;
};

// What the priors' rotation energies share within one evaluation: the motion's rotation steps,
// made on first use (the velocity and acceleration priors both read them).
class RotationContext {
 public:
  explicit RotationContext(const Variables& v) : v_(v) {}
  const RotationSteps& steps() {
    if (!steps_) steps_ = rotation_steps(v_);
    return *steps_;
  }

 private:
  const Variables& v_;
  std::optional<RotationSteps> steps_;
};

class Prior {
 public:
  virtual ~Prior() = default;
  virtual const char* name() const = 0;
  // After the initialisation, before the stages: every prior's fit_start (statistical fits of
  // what positions cannot see, reported as stages), then every prior's project_start.
  virtual void fit_start(Variables&, std::vector<StageReport>&) {}
  virtual void project_start(Variables&) {}
  // At a stage's start, before and after each of its Adam steps (it counts from 0 in the stage).
  virtual void begin_stage(const Variables&) {}
  virtual void before_step(const Variables&, int /*it*/, int /*iterations*/) {}
  virtual void after_step(Variables&, int /*it*/) {}
  // Energies: on joint positions (before the positions' backward pass) or on rotations directly.
  virtual bool on_positions() const { return false; }
  virtual double positions(PositionTerms&) { return 0; }
  virtual double rotations(const Variables&, Gradient*, RotationContext&) { return 0; }
  // After the stages: a last projection, reported as a stage.
  virtual void finish(Variables&, std::vector<StageReport>&) {}
};

// The priors of one task run, in the registry's order (which fixes the order gradients add in).
class PriorSet {
 public:
  void add(std::unique_ptr<Prior> p, PriorStage stage);
  bool empty() const { return priors_.empty(); }
  bool has_second_stage() const;  // a prior that only the second stage runs is in the set
  bool on_positions(PriorStage s) const;
  std::string names() const;  // "pose,rotation,...", or "none"

  void start(Variables& v, std::vector<StageReport>& reports);
  void begin_stage(const Variables& v, PriorStage s);
  void before_step(const Variables& v, int it, int iterations, PriorStage s);
  void after_step(Variables& v, int it, PriorStage s);
  double positions(PositionTerms& p, PriorStage s);
  double rotations(const Variables& v, Gradient* g, PriorStage s);
  void finish(Variables& v, std::vector<StageReport>& reports);

 private:
  struct Entry {
    std::unique_ptr<Prior> prior;
    PriorStage stage;
  };
  template <typename F>
  void each(PriorStage s, F f);
  std::vector<Entry> priors_;
};

// The registry: every prior `--priors` can name, in the order a PriorSet runs them.
struct PriorEntry {
  const char* name;
  const char* help;  // what the switch turns on, for the CLI's help
  PriorStage stage;
  // The prior for this task, or null where it has nothing to add (weight 0, the model lacks it,
  // the task has no gap for it).
  std::unique_ptr<Prior> (*make)(const PriorTask&, const PriorOptions&);
};
const std::vector<PriorEntry>& prior_registry();

// The set o.use switches on, from the registry.
PriorSet make_priors(const PriorTask& task, const PriorOptions& o);
// Variables::prior_bone for the task (PriorOptions::training_body); start_priors does it.
void set_prior_body(const Model& model, const PriorOptions& o, Variables& v);
// make_priors, then the set's start hooks on the initialised variables, their reports into stages.
PriorSet start_priors(const PriorTask& task, const PriorOptions& o, Variables& v, std::vector<StageReport>& stages);
// Whether a task with these options has a second stage (a Second-stage prior switched on).
bool second_stage_wanted(const Priors& use);

// One Adam stage of a task: per iteration the priors' before-step hooks, the energy and its
// gradient, a step on the manifold, the after-step hooks.
struct StageRun {
  StageRun(std::string stage_name, int stage_iterations, PriorStage priors_stage, AdamRates adam_rates)
      : name(std::move(stage_name)), iterations(stage_iterations), stage(priors_stage), rates(adam_rates) {}
  std::string name;
  int iterations = 0;
  PriorStage stage = PriorStage::Second;  // which priors take part
  AdamRates rates;
  std::vector<bool> frozen;  // per frame, true to leave it; empty: none
  bool freeze_bones = false;
  // Over the last decay_fraction of the iterations the rates fall (a half cosine) to final_scale
  // of themselves, so the last iterate settles instead of stepping at full rate (0: no decay).
  double decay_fraction = 0, final_scale = 1;
  std::function<void(int it)> after_step;  // the task's own work after the priors' (may be empty)
  std::function<void(int done)> progress;  // iterations done in this stage (may be empty)
};

// The rates of iteration `it` of a stage (its decay applied).
AdamRates stage_rates(const StageRun& run, int it);

// The task's energy at the stage's priors, accumulating into the gradient when one is given.
using StageEnergy = std::function<double(PriorStage, Gradient*)>;
// Runs the stage and reports its energies (StageReport::record throws on a divergence).
StageReport run_stage(const StageRun& run, Variables& v, Adam& adam, PriorSet& priors, const StageEnergy& energy);

}  // namespace nrmf::tto
