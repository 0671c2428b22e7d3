// The three field evaluators of one model on one backend, with the frame rate their velocity and
// acceleration inputs are scaled by (DESIGN §1): what the integrator and every task take.
#pragma once

#include <memory>

#include "kernels/error.hpp"
#include "kernels/mlp/evaluator.hpp"

namespace nrmf {

struct FieldSet {
  std::unique_ptr<mlp::FieldEvaluator> pose, velocity, acceleration;
  std::unique_ptr<mlp::FieldEvaluator> trajectory;  // null when the model has no trajectory field
  double fps = 30.0;

  mlp::FieldEvaluator& operator[](FieldKind k) const {
    mlp::FieldEvaluator* e = k == FieldKind::Pose ? pose.get() : k == FieldKind::Velocity ? velocity.get() : acceleration.get();
    if (!e) throw Error(std::string("the ") + field_name(k) + " field has no evaluator");
    return *e;
  }
};

}  // namespace nrmf
