// Per-frame field values of a motion (`nrmf score`): f_R(theta_t), f_w(w_t | theta_t) and
// f_a(a_t | theta_t, w_t) with the forward-difference states of DESIGN §2.
#pragma once

#include <functional>
#include <vector>

#include "host/fields/model.hpp"
#include "host/motion/motion.hpp"
#include "kernels/mlp/evaluator.hpp"

namespace nrmf {

struct FrameScores {
  std::vector<float> pose;          // T values
  std::vector<float> velocity;      // T - 1 values
  std::vector<float> acceleration;  // T - 2 values
};

// One evaluator per field, created by make(net) (the backend choice).
using EvaluatorFactory = std::function<std::unique_ptr<mlp::FieldEvaluator>(const mlp::FieldNet&)>;
FrameScores score_motion(const Model& model, const Motion& m, const EvaluatorFactory& make);

}  // namespace nrmf
