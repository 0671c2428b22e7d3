// Per-frame field values of a motion (`nrmf score`): f_R(theta_t), f_w(w_t | theta_t) and
// f_a(a_t | theta_t, w_t) with the forward-difference states of DESIGN §2.
#pragma once

#include <functional>
#include <vector>

#include "host/model/model.hpp"
#include "host/motion/motion.hpp"
#include "kernels/mlp/field_set.hpp"

namespace nrmf {

struct FrameScores {
  std::vector<float> pose;          // T values
  std::vector<float> velocity;      // T - 1 values
  std::vector<float> acceleration;  // T - 2 values
};

// The model gives the skeleton the motion must have; the fields are its fields on some backend.
FrameScores score_motion(const Model& model, const FieldSet& fields, const Motion& m);

}  // namespace nrmf
