// The priors' energies on rotations with analytic gradients (DESIGN §1, §8): the pose field on
// every frame, the velocity and acceleration fields on finite differences of the current motion,
// and the model's Gaussian rotation prior. Gradients add into right perturbations of rotations.
#pragma once

#include <vector>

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
// The modelled joints' rotation steps phi_tj = Log(q_tj^-1 q_{t+1,j}) with the Jacobians of phi
// with respect to right perturbations of q_t (-Jr^-1(phi)^T) and q_{t+1} (Jr^-1(phi)): what the
// velocity and acceleration priors both read, so one energy evaluation makes them once.
struct RotationStep {
  Eigen::Vector3d phi;
  Eigen::Matrix3d d_prev, d_next;
};
using RotationSteps = std::vector<RotationStep>;  // (frames - 1) x 21
RotationSteps rotation_steps(const Variables& v);
// The two priors on steps already made (st: rotation_steps(v)).
double velocity_prior(mlp::FieldEvaluator& vel, const Variables& v, const RotationSteps& st, double w, double fps, Gradient* g,
                      PriorPenalty p);
double acceleration_prior(mlp::FieldEvaluator& acc, const Variables& v, const RotationSteps& st, double w, double fps, Gradient* g,
                          PriorPenalty p);

}  // namespace nrmf::tto
