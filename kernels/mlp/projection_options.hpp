// RMF-Grad's options and per-sample results (DESIGN §1, §8), apart from the loops so that the
// evaluator interface can declare projection without including them. Results are values: a
// projection that did not converge says so.
#pragma once

namespace nrmf {

enum class PoseStepRule {
  Group,  // q_j <- q_j Exp(-alpha f g_j / |g_j|), g_j the body-frame gradient (right-trivialised)
  Nrdf,   // NRDF: q_j <- normalize(q_j - alpha f t_j / |t_j|), t_j the gradient projected on T_q S^3
};

struct ProjectionOptions {
  PoseStepRule rule = PoseStepRule::Group;
  double alpha = 1.0;  // pose step: alpha * f per joint (rad of half-angle distance units)
  double eta = 0.5;    // velocity / acceleration Newton damping
  int max_iterations = 30;
  double tolerance = 2e-3;     // converged once f <= tolerance
  double min_decrease = 1e-6;  // stop when f stops decreasing by more than this
};

struct ProjectionResult {
  int iterations = 0;
  double f_initial = 0, f_final = 0;
  bool converged = false;
};

}  // namespace nrmf
