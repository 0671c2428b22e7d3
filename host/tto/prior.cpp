// The registry of priors and a task's PriorSet (prior.hpp): each prior's name, what its switch turns
// on and how a task makes it; each hook run over the priors that take part in the stage, in the
// registry's order, so every run adds the same gradients the same way.
#include "host/tto/prior.hpp"

#include <cmath>

#include "host/tto/body_scale.hpp"
#include "host/tto/classical_priors.hpp"
#include "host/tto/field_priors.hpp"
#include "host/tto/score_prior.hpp"
#include "host/tto/trajectory_prior.hpp"

namespace nrmf::tto {

void PriorSet::add(std::unique_ptr<Prior> p, PriorStage stage) {
  if (p) priors_.push_back({std::move(p), stage});
}

template <typename F>
void PriorSet::each(PriorStage s, F f) {
  for (Entry& e : priors_)
    if (e.stage <= s) f(*e.prior);
}

bool PriorSet::has_second_stage() const {
  for (const Entry& e : priors_)
    if (e.stage == PriorStage::Second) return true;
  return false;
}

bool PriorSet::on_positions(PriorStage s) const {
  for (const Entry& e : priors_)
    if (e.stage <= s && e.prior->on_positions()) return true;
  return false;
}

std::string PriorSet::names() const {
  std::string s;
  for (const Entry& e : priors_) {
    if (!s.empty()) s += ',';
    s += e.prior->name();
  }
  return s.empty() ? "none" : s;
}

void PriorSet::start(Variables& v, std::vector<StageReport>& reports) {
  each(PriorStage::Second, [&](Prior& p) { p.fit_start(v, reports); });
  each(PriorStage::Second, [&](Prior& p) { p.project_start(v); });
}

void PriorSet::begin_stage(const Variables& v, PriorStage s) {
  each(s, [&](Prior& p) { p.begin_stage(v); });
}

void PriorSet::before_step(const Variables& v, int it, int iterations, PriorStage s) {
  each(s, [&](Prior& p) { p.before_step(v, it, iterations); });
}

void PriorSet::after_step(Variables& v, int it, PriorStage s) {
  each(s, [&](Prior& p) { p.after_step(v, it); });
}

double PriorSet::positions(PositionTerms& terms, PriorStage s) {
  double e = 0;
  each(s, [&](Prior& p) {
    if (p.on_positions()) e += p.positions(terms);
  });
  return e;
}

double PriorSet::rotations(const Variables& v, Gradient* g, PriorStage s) {
  double e = 0;
  RotationContext context(v);
  each(s, [&](Prior& p) { e += p.rotations(v, g, context); });
  return e;
}

void PriorSet::finish(Variables& v, std::vector<StageReport>& reports) {
  each(PriorStage::Second, [&](Prior& p) { p.finish(v, reports); });
}

const std::vector<PriorEntry>& prior_registry() {
  static const std::vector<PriorEntry> registry = {
      {"pose", "the pose field: its energy, its projections after the start and of every output pose", PriorStage::First, make_pose_prior},
      {"rotation", "the model's Gaussian of local rotations: its fit after the start, its energy", PriorStage::First, make_rotation_prior},
      {"velocity", "the velocity field on the motion's steps", PriorStage::Second, make_velocity_prior},
      {"acceleration", "the acceleration field on the motion's steps", PriorStage::Second, make_acceleration_prior},
      {"library", "motion matching on the model's motion library, in-betweening only", PriorStage::First, make_library_prior},
      {"window", "the model's Gaussian over 21-frame windows of joints", PriorStage::First, make_window_prior},
      {"trajectory", "the model's trajectory field over windows of joints, its weight annealed", PriorStage::First, make_trajectory_prior},
      {"score",
       "the model's window denoiser, a score model trained by denoising score matching: the joints pulled to its output, its noise level "
       "annealed",
       PriorStage::First, make_score_prior},
  };
  return registry;
}

PriorSet make_priors(const PriorTask& task, const PriorOptions& o) {
  PriorSet set;
  for (const PriorEntry& e : prior_registry())
    if (o.use.has(e.name)) set.add(e.make(task, o), e.stage);
  return set;
}

void set_prior_body(const Model& model, const PriorOptions& o, Variables& v) {
  v.prior_bone = o.training_body ? prior_bones(model, v.bone) : std::vector<double>{};
}

PriorSet start_priors(const PriorTask& task, const PriorOptions& o, Variables& v, std::vector<StageReport>& stages) {
  set_prior_body(task.model, o, v);
  PriorSet set = make_priors(task, o);
  set.start(v, stages);
  return set;
}

bool second_stage_wanted(const Priors& use) {
  for (const PriorEntry& e : prior_registry())
    if (e.stage == PriorStage::Second && use.has(e.name)) return true;
  return false;
}

std::string priors_help() {
  std::string s = "Priors, a comma list of: ";
  for (const PriorEntry& e : prior_registry()) s += std::string(e.name) + " (" + e.help + "); ";
  return s + "or none (ablations)";
}

AdamRates stage_rates(const StageRun& run, int it) {
  const int n = int(std::lround(run.decay_fraction * run.iterations)), start = run.iterations - n;
  if (n <= 0 || it < start) return run.rates;
  const double u = double(it - start + 1) / n;  // (0, 1]
  const double s = run.final_scale + (1 - run.final_scale) * 0.5 * (1 + std::cos(M_PI * u));
  AdamRates r = run.rates;
  r.rotation *= s, r.root *= s, r.bone *= s;
  return r;
}

StageReport run_stage(const StageRun& run, Variables& v, Adam& adam, PriorSet& priors, const StageEnergy& energy) {
  StageReport report{run.name};
  Gradient g(v);
  for (int it = 0; it < run.iterations; ++it) {
    // Priors that hold state taken from the motion (the window prior's canonical frames) update it
    // before the energy, so a step's energy and gradient always see the same windows.
    priors.before_step(v, it, run.iterations, run.stage);
    g.clear();
    report.record(energy(run.stage, &g));
    adam.step(v, g, stage_rates(run, it), run.frozen, run.freeze_bones);
    // Projections run after the step and before the task's own work, which may read the result.
    priors.after_step(v, it, run.stage);
    if (run.after_step) run.after_step(it);
    if (run.progress) run.progress(it + 1);
  }
  report.finish();
  return report;
}

}  // namespace nrmf::tto
