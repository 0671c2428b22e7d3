// train_window_denoiser (window_denoiser_training.hpp): the clean windows once, each step a batch
// drawn from (seed, step), the MLP's gradient by hand through Eigen, Adam with a cosine rate.
#include "host/training/window_denoiser_training.hpp"

#include <chrono>
#include <cmath>
#include <random>

#include "host/priors/window_prior.hpp"
#include "host/training/trajectory_training.hpp"
#include "kernels/error.hpp"

namespace nrmf {

using Eigen::MatrixXf;
using Eigen::VectorXf;
using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

double window_denoiser_loss(const WindowDenoiser& d, const WindowPrior& prior, const MatrixXf& Z0, const MatrixXf& Z, const VectorXf& sig,
                            std::vector<float>* grad) {
  DenoiserPass pass;
  const MatrixXf out = denoise_windows(d, prior, sig, Z, &pass);
  const double n = double(Z.cols()) * double(Z.rows());
  // D = W + sigma g_out, so d loss / d g_out = 2 (D - z0) / sigma^2 * sigma / n = 2 r / n.
  const MatrixXf r = (out - Z0) * sig.cwiseInverse().asDiagonal();
  const double loss = double(r.squaredNorm()) / n;
  if (!grad) return loss;
  grad->assign(d.params.size(), 0.0f);
  const auto shape = d.shape();
  MatrixXf delta = r * float(2.0 / n);
  for (size_t l = shape.size(); l-- > 0;) {
    Eigen::Map<RowMajor>(grad->data() + shape[l].w, shape[l].out, shape[l].in).noalias() = delta * pass.a[l].transpose();
    Eigen::Map<VectorXf>(grad->data() + shape[l].b, shape[l].out) = delta.rowwise().sum();
    if (l == 0) break;
    const Eigen::Map<const RowMajor> W(d.params.data() + shape[l].w, shape[l].out, shape[l].in);
    const MatrixXf da = W.transpose() * delta;
    // SiLU'(z) = s (1 + z (1 - s)), s = sigmoid(z).
    const Eigen::ArrayXXf s = 1.0f / (1.0f + (-pass.z[l - 1].array()).exp());
    delta = (da.array() * s * (1.0f + pass.z[l - 1].array() * (1.0f - s))).matrix();
  }
  return loss;
}

WindowDenoiser train_window_denoiser(const std::vector<Trial>& trials, bool with_held_out, const WindowPrior& prior,
                                     const WindowDenoiserTrainOptions& o, WindowDenoiserTrainReport* report,
                                     const std::function<void(int, int, double)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  if (report) *report = WindowDenoiserTrainReport{};
  if (prior.empty()) return WindowDenoiser{};
  const int L = prior.length, J = prior.joints, D = prior.dimension();
  const std::vector<int> mirror = mirror_joints(canonical_body());
  std::vector<VectorXf> clean;
  for_each_training_window(trials, with_held_out, L, o.stride, [&](const std::vector<Eigen::Vector3d>& pos, const WindowFrame& f) {
    clean.push_back(window_coordinates(prior, f, pos.data()).cast<float>());
    if (!o.mirror) return;
    // x -> -x with left and right swapped keeps the canonical frame (the hips still point along +x).
    VectorXf m(D);
    for (int l = 0; l < L; ++l)
      for (int i = 0; i < J; ++i)
        for (int a = 0; a < 3; ++a) m[3 * (l * J + i) + a] = (a == 0 ? -1.0f : 1.0f) * clean.back()[3 * (l * J + mirror[size_t(i)]) + a];
    clean.push_back(m);
  });
  if (clean.empty()) return WindowDenoiser{};
  WindowDenoiser d = make_window_denoiser(L, J, o.hidden, o.layers, o.seed);
  // The inputs' scale: the spread of each coordinate about the prior's mean.
  VectorXf sq = VectorXf::Zero(D);
  const VectorXf mean = prior.mean.cast<float>();
  for (const VectorXf& z : clean) sq.array() += (z - mean).array().square();
  d.scale = (sq / float(clean.size())).array().sqrt().max(1e-3f);

  std::vector<float> m(d.params.size(), 0.0f), v(d.params.size(), 0.0f), grad(d.params.size());
  const double log_lo = std::log(o.sigma_min), log_hi = std::log(o.sigma_max);
  const int B = o.batch;
  double recent = 0;
  int recent_n = 0;
  MatrixXf Z0(D, B), Z(D, B);
  VectorXf sig(B);
  for (int step = 0; step < o.steps; ++step) {
    std::mt19937_64 rng(o.seed * 0x9E3779B97F4A7C15ull + uint64_t(step));
    std::uniform_int_distribution<size_t> pick(0, clean.size() - 1);
    std::uniform_real_distribution<double> u(log_lo, log_hi);
    std::normal_distribution<float> g(0.0f, 1.0f);
    for (int c = 0; c < B; ++c) {
      Z0.col(c) = clean[pick(rng)];
      sig[c] = float(std::exp(u(rng)));
      for (int k = 0; k < D; ++k) Z(k, c) = Z0(k, c) + sig[c] * g(rng);
    }
    const double loss = window_denoiser_loss(d, prior, Z0, Z, sig, &grad);
    const double progress_share = o.steps > 1 ? double(step) / (o.steps - 1) : 1.0;
    const float lr = float(o.lr * (0.01 + 0.99 * 0.5 * (1 + std::cos(M_PI * progress_share))));
    const float b1 = 0.9f, b2 = 0.999f, eps = 1e-8f;
    const float c1 = 1.0f - std::pow(b1, float(step + 1)), c2 = 1.0f - std::pow(b2, float(step + 1));
    for (size_t k = 0; k < d.params.size(); ++k) {
      m[k] = b1 * m[k] + (1 - b1) * grad[k];
      v[k] = b2 * v[k] + (1 - b2) * grad[k] * grad[k];
      d.params[k] -= lr * (m[k] / c1) / (std::sqrt(v[k] / c2) + eps);
    }
    if (step >= o.steps - 100) recent += loss, ++recent_n;
    if (progress) progress(step + 1, o.steps, loss);
  }
  if (report) {
    report->windows = long(clean.size());
    report->loss = recent_n ? recent / recent_n : 0;
    report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return d;
}

}  // namespace nrmf
