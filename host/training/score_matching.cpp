// ScoreMatching (score_matching.hpp). With g = grad_x phi and a fixed v, v . dg/dtheta is
// d/dtheta of v . grad_x phi = d/dtheta (phi(x + h v) - phi(x - h v)) / 2h + O(h^2), and
// d phi / d theta = D f df/dtheta: two parameter-gradient passes seeded with +-D f(x +- h v) / 2h.
#include "host/training/score_matching.hpp"

#include <cmath>

namespace nrmf {

double ScoreMatching::prepare(mlp::FieldEvaluator& eval, const float* x, const float* delta, const float* sigma, int rows, int D,
                              double scale, double step) {
  rows_ = rows, D_ = D;
  const size_t n = size_t(std::max(rows, 1));
  dfdx_.resize(n * D), xp_.resize(n * D), xm_.resize(n * D);
  fp_.resize(n), fm_.resize(n), sp_.resize(n), sm_.resize(n);
  if (rows == 0) return 0;
  eval.forward_grad(x, rows, fp_.data(), dfdx_.data());
  double loss = 0;
  for (int i = 0; i < rows; ++i) {
    const double sigma2 = double(sigma[i]) * sigma[i], phi_scale = double(D) * fp_[i];
    const float* g = &dfdx_[size_t(i) * D];
    const float* d = &delta[size_t(i) * D];
    float* v = &xp_[size_t(i) * D];
    double r2 = 0, v2 = 0;
    for (int k = 0; k < D; ++k) {
      const double r = phi_scale * g[k] - d[k];
      r2 += r * r;
      v[k] = float(scale * 2 * r / (D * sigma2));
      v2 += double(v[k]) * v[k];
    }
    loss += r2 / (D * sigma2);
    const double h = v2 > 0 ? step * std::sqrt(sigma2 * D / v2) : 0.0;
    const float* xi = x + size_t(i) * D;
    float* m = &xm_[size_t(i) * D];
    for (int k = 0; k < D; ++k) {
      const float s = float(h * v[k]);
      m[k] = xi[k] - s, v[k] = xi[k] + s;
    }
    sp_[i] = float(h);
  }
  eval.forward(xp_.data(), rows, fp_.data());
  eval.forward(xm_.data(), rows, fm_.data());
  for (int i = 0; i < rows; ++i) {
    const double h = sp_[i];
    sp_[i] = h > 0 ? float(D * double(fp_[i]) / (2 * h)) : 0.0f;
    sm_[i] = h > 0 ? float(-D * double(fm_[i]) / (2 * h)) : 0.0f;
  }
  return loss;
}

void ScoreMatching::add_gradient(mlp::FieldEvaluator& eval, int a, int count, float* grad) {
  const int c = std::min(count, rows_ - a);
  if (c <= 0) return;
  eval.backward_params(&xp_[size_t(a) * D_], c, &sp_[size_t(a)], &fp_[size_t(a)], grad);
  eval.backward_params(&xm_[size_t(a) * D_], c, &sm_[size_t(a)], &fm_[size_t(a)], grad);
}

}  // namespace nrmf
