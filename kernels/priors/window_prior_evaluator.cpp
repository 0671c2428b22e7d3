// WindowPriorEvaluator (window_prior_evaluator.hpp): window_prior_cost's two basis products in
// float on the register-tiled kernel (mlp/evaluator_dispatch.hpp), buffers kept for the task.
#include "kernels/priors/window_prior_evaluator.hpp"

#include <omp.h>

#include <algorithm>

#include "kernels/mlp/evaluator_dispatch.hpp"

namespace nrmf {

namespace {

int padded(int n) { return (n + mlp::kProductAlign - 1) / mlp::kProductAlign * mlp::kProductAlign; }

}  // namespace

WindowPriorEvaluator::WindowPriorEvaluator(const WindowPrior& prior)
    : length_(prior.length),
      joints_(prior.joints),
      dim_(prior.empty() ? 0 : prior.dimension()),
      rank_(int(prior.basis.cols())),
      mean_(prior.mean.cast<float>()),
      weight_((prior.variance.array().inverse() - 1.0 / prior.residual_variance).cast<float>()),
      inv_s2_(prior.empty() ? 0.0f : float(1.0 / prior.residual_variance)) {
  // U row-major (dim x rank) and U^T row-major (rank x dim), the two products' inputs with the
  // basis along the samples; both padded with zeros to whole vectors, so the coordinates c past
  // the rank come out 0 and the second product may run over all of them.
  const int ld = padded(dim_), rp = padded(rank_);
  u_.assign(size_t(dim_) * rp, 0.0f);
  ut_.assign(size_t(rp) * ld, 0.0f);
  for (int m = 0; m < rank_; ++m)
    for (int d = 0; d < dim_; ++d) u_[size_t(d) * rp + m] = ut_[size_t(m) * ld + d] = float(prior.basis(d, m));
}

double WindowPriorEvaluator::cost(const std::vector<WindowFrame>& windows, const Eigen::Vector3d* p, double w, Eigen::Vector3d* J_cost_p) {
  if (length_ == 0 || windows.empty() || w == 0) return 0;
  const int L = length_, J = joints_, n = int(windows.size()), D = dim_, K = rank_, ld = padded(D), rp = padded(K);
  // One row per window: c^T = r^T U and g^T = (weight c)^T U^T, with the basis along the rows the
  // tiled kernel vectorises over.
  r_.resize(size_t(n) * D);
  c_.resize(size_t(n) * rp);
  costs_.assign(size_t(n), 0.0);
#pragma omp parallel for schedule(static) if (n >= 8)
  for (int k = 0; k < n; ++k) {
    const WindowFrame& f = windows[size_t(k)];
    float* r = &r_[size_t(k) * D];
    for (int l = 0; l < L; ++l)
      for (int i = 0; i < J; ++i) {
        const int d = 3 * (l * J + i);
        const Eigen::Vector3f z = (f.turn * (p[size_t(f.start + l) * J + i] - f.centre)).cast<float>() - mean_.segment<3>(d);
        r[d] = z[0], r[d + 1] = z[1], r[d + 2] = z[2];
      }
  }
  // The same identities as window_prior_cost: c = U^T r, C^-1 r = U (weight c) + r / s2.
  mlp::dense_products(r_.data(), n, D, u_.data(), K, rp, c_.data(), false);
  const bool grad = J_cost_p != nullptr;
#pragma omp parallel for schedule(static) if (n >= 8)
  for (int k = 0; k < n; ++k) {
    float* c = &c_[size_t(k) * rp];
    const float* r = &r_[size_t(k) * D];
    float sc = 0, sr = 0;
    for (int m = 0; m < K; ++m) sc += c[m] * c[m] * weight_[m];
    for (int d = 0; d < D; ++d) sr += r[d] * r[d];
    costs_[k] = double(sc) + double(sr) * inv_s2_;
    if (grad)
      for (int m = 0; m < K; ++m) c[m] *= weight_[m];
  }
  double cost = 0;
  for (int k = 0; k < n; ++k) cost += costs_[k];
  if (grad) {
    g_.resize(size_t(n) * ld);
    mlp::dense_products(c_.data(), n, rp, ut_.data(), D, ld, g_.data(), false);
    back_.resize(size_t(n));
    int frames = 0;
    for (int k = 0; k < n; ++k) {
      back_[size_t(k)] = w * windows[size_t(k)].turn.transpose();
      frames = std::max(frames, windows[size_t(k)].start + L);
    }
    // Each frame gathers from the windows that hold it, in window order: threads write disjoint
    // frames and the sums do not depend on the thread count.
#pragma omp parallel for schedule(static) if (n >= 8)
    for (int u = 0; u < frames; ++u)
      for (int k = 0; k < n; ++k) {
        const int l = u - windows[size_t(k)].start;
        if (l < 0 || l >= L) continue;
        const float* g = &g_[size_t(k) * ld + 3 * l * J];
        const float* r = &r_[size_t(k) * D + 3 * l * J];
        for (int i = 0; i < J; ++i) {
          const Eigen::Vector3d gk(g[3 * i] + r[3 * i] * inv_s2_, g[3 * i + 1] + r[3 * i + 1] * inv_s2_,
                                   g[3 * i + 2] + r[3 * i + 2] * inv_s2_);
          J_cost_p[size_t(u) * J + i] += back_[size_t(k)] * gk;
        }
      }
  }
  return 0.5 * w * cost;
}

}  // namespace nrmf
