// The priors' energies on rotations with analytic gradients (DESIGN §1, §8): the pose field on
// every frame, the velocity and acceleration fields on finite differences of the current motion,
// and the model's Gaussian rotation prior. Gradients add into right perturbations of rotations.
#pragma once

#include "host/tto/variables.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/priors/rotation_prior.hpp"

namespace nrmf::tto {

// How a prior turns a field value into energy: w f (a constant pull of size w, however close the
// state already is) or w f^2 (a pull that fades as the state reaches the field's zero set, so the
// data decides among states the field cannot tell apart).
enum class PriorPenalty { Linear, Squared };
// E = w sum_t f_R(theta_t) (or its square).
double pose_prior(mlp::FieldEvaluator& pose, const Variables& v, double w, Gradient* g, PriorPenalty p = PriorPenalty::Linear);
// E = w sum_t 1/2 e_t^T C^-1 e_t: the model's Gaussian rotation prior (rotation_prior.hpp) as an
// energy on every frame's local rotations.
double rotation_prior_energy(const RotationPrior& p, const Variables& v, double w, Gradient* g);
// E = w sum_t f_w(w_t | theta_t), w_t = Log(R_t^T R_{t+1}) fps.
double velocity_prior(mlp::FieldEvaluator& vel, const Variables& v, double w, double fps, Gradient* g,
                      PriorPenalty p = PriorPenalty::Linear);
// E = w sum_t f_a(a_t | theta_t, w_t), a_t = (w_{t+1} - w_t) fps.
double acceleration_prior(mlp::FieldEvaluator& acc, const Variables& v, double w, double fps, Gradient* g,
                          PriorPenalty p = PriorPenalty::Linear);
// velocity_prior + acceleration_prior (a null evaluator or zero weight leaves its term out) on one
// pass over the rotation steps both read.
double motion_priors(mlp::FieldEvaluator* vel, double w_vel, mlp::FieldEvaluator* acc, double w_acc, const Variables& v, double fps,
                     Gradient* g, PriorPenalty p = PriorPenalty::Linear);

}  // namespace nrmf::tto
