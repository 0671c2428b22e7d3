// The three learned fields as priors (prior.hpp; DESIGN §1, §8): the pose field's energy, its
// projections in the fibre and in the joints' metric, and the velocity and acceleration fields'
// energies on finite differences of the current motion.
#include "host/tto/field_priors.hpp"

#include <algorithm>

#include "kernels/projection/fibre_projection.hpp"

namespace nrmf::tto {

namespace {

void project_in_fibre(const FieldSet& fields, Variables& v, int iterations, int grid) {
  if (iterations <= 0) return;
  FibreProjectionOptions o;
  o.max_iterations = iterations;
  o.grid = grid;
  project_poses_in_fibre(fields[FieldKind::Pose], v.skeleton(), v.rot.data(), v.frames, o);
}

class PosePrior final : public Prior {
 public:
  PosePrior(const PriorTask& t, const PriorOptions& o) : fields_(t.fields), o_(o), scene_(t.scene) {}
  const char* name() const override { return "pose"; }
  void project_start(Variables& v) override { project_in_fibre(fields_, v, o_.fibre_iterations, o_.fibre_grid); }
  void after_step(Variables& v, int it) override {
    if (o_.fibre_every > 0 && (it + 1) % o_.fibre_every == 0) project_in_fibre(fields_, v, o_.fibre_iterations, 0);
  }
  double rotations(const Variables& v, Gradient* g, RotationContext&) override {
    return pose_prior(fields_[FieldKind::Pose], v, o_.weights.pose, g, o_.penalty);
  }
  // Not with a scene: the projection does not see it and moved bodies into it (fit2d's frames
  // clear of the scene 1.000 -> 0.979).
  void finish(Variables& v, std::vector<StageReport>& reports) override {
    if (scene_) return;
    if (auto s = project_output_poses(fields_, v, o_.metric)) reports.push_back(*s);
  }

 private:
  const FieldSet& fields_;
  PriorOptions o_;
  bool scene_;
};

// The velocity or the acceleration field on the motion's steps.
class TemporalFieldPrior final : public Prior {
 public:
  using Energy = double (*)(mlp::FieldEvaluator&, const Variables&, const RotationSteps&, double, double, Gradient*, PriorPenalty);
  TemporalFieldPrior(const PriorTask& t, const PriorOptions& o, FieldKind kind)
      : fields_(t.fields),
        kind_(kind),
        w_(kind == FieldKind::Velocity ? o.weights.velocity : o.weights.acceleration),
        penalty_(o.penalty),
        energy_(kind == FieldKind::Velocity ? static_cast<Energy>(velocity_prior) : static_cast<Energy>(acceleration_prior)) {}
  const char* name() const override { return field_name(kind_); }
  double rotations(const Variables& v, Gradient* g, RotationContext& context) override {
    return w_ == 0 ? 0.0 : energy_(fields_[kind_], v, context.steps(), w_, fields_.fps, g, penalty_);
  }

 private:
  const FieldSet& fields_;
  FieldKind kind_;
  double w_;
  PriorPenalty penalty_;
  Energy energy_;
};

}  // namespace

std::optional<StageReport> project_output_poses(const FieldSet& fields, Variables& v, const MetricProjectionOptions& o) {
  if (o.max_iterations <= 0) return std::nullopt;
  const auto res = project_poses_in_position_metric(fields[FieldKind::Pose], v.skeleton(), v.rot.data(), v.root.data(), v.frames, o);
  StageReport s{"pose projection in the joints' metric"};
  double f0 = 0, f1 = 0;
  bool capped = false;
  for (const ProjectionResult& r : res) {
    f0 += r.f_initial, f1 += r.f_final;
    s.iterations = std::max(s.iterations, r.iterations);
    capped = capped || (!r.converged && r.iterations >= o.max_iterations);
  }
  s.energy_start = f0 / std::max<size_t>(1, res.size()), s.energy_end = f1 / std::max<size_t>(1, res.size());
  s.last_relative_change = (s.energy_start - s.energy_end) / std::max(s.energy_start, 1e-12);
  s.converged = !capped;
  return s;
}

std::unique_ptr<Prior> make_pose_prior(const PriorTask& t, const PriorOptions& o) { return std::make_unique<PosePrior>(t, o); }
std::unique_ptr<Prior> make_velocity_prior(const PriorTask& t, const PriorOptions& o) {
  return std::make_unique<TemporalFieldPrior>(t, o, FieldKind::Velocity);
}
std::unique_ptr<Prior> make_acceleration_prior(const PriorTask& t, const PriorOptions& o) {
  return std::make_unique<TemporalFieldPrior>(t, o, FieldKind::Acceleration);
}

}  // namespace nrmf::tto
