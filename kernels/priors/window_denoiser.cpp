// The window denoiser's forward pass and clip filter (window_denoiser.hpp): Eigen's products where
// training keeps the pass, the fast path's tiles otherwise; a clip's windows go through as one batch.
#include "kernels/priors/window_denoiser.hpp"

#include <cmath>
#include <random>

#include "kernels/error.hpp"
#include "kernels/mlp/evaluator_dispatch.hpp"

namespace nrmf {

using Eigen::MatrixXf;
using Eigen::VectorXf;

namespace {

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void silu(const MatrixXf& z, MatrixXf& a) { a = z.array() / (1.0f + (-z.array()).exp()); }

}  // namespace

WindowDenoiser make_window_denoiser(int length, int joints, int hidden, int layers, uint64_t seed) {
  if (length < 2 || joints < 1 || hidden < 1 || layers < 1)
    throw Error("window denoiser: length, joints, hidden and layers must be positive");
  WindowDenoiser d;
  d.length = length, d.joints = joints, d.hidden = hidden, d.layers = layers;
  const auto s = d.shape();
  d.params.assign(s.back().b + s.back().out, 0.0f);
  std::mt19937_64 rng(seed);
  for (size_t l = 0; l + 1 < s.size(); ++l) {
    std::normal_distribution<float> g(0.0f, std::sqrt(2.0f / float(s[l].in)));
    for (size_t k = 0; k < size_t(s[l].in) * s[l].out; ++k) d.params[s[l].w + k] = g(rng);
  }
  d.scale = VectorXf::Ones(d.dimension());
  return d;
}

MatrixXf wiener_windows(const WindowPrior& prior, const VectorXf& sigmas, const MatrixXf& Z) {
  const MatrixXf U = prior.basis.cast<float>();
  const VectorXf mean = prior.mean.cast<float>(), var = prior.variance.cast<float>();
  const MatrixXf R = Z.colwise() - mean;
  MatrixXf C = U.transpose() * R;
  VectorXf rest(Z.cols());
  for (Eigen::Index n = 0; n < Z.cols(); ++n) {
    const float s2 = sigmas[n] * sigmas[n];
    rest[n] = float(prior.residual_variance / (prior.residual_variance + s2));
    // C (C + s2 I)^-1: each principal direction shrinks by v / (v + s2), the rest by r / (r + s2).
    C.col(n).array() *= var.array() / (var.array() + s2) - rest[n];
  }
  MatrixXf W = U * C;
  W += R * rest.asDiagonal();
  return W.colwise() + mean;
}

namespace {

// Without a pass to keep: the layers on the fast path's register tiles (mlp::dense_products, run
// on this CPU's widest instruction set and threads), activations feature-major with rows padded
// to whole vectors of samples. A clip's refresh in denoise takes about a tenth of Eigen's time.
MatrixXf denoise_fast(const WindowDenoiser& d, const WindowPrior& prior, const VectorXf& sigmas, const MatrixXf& Z) {
  const int D = d.dimension(), n = int(Z.cols());
  const int stride = (n + mlp::kProductAlign - 1) / mlp::kProductAlign * mlp::kProductAlign;
  const MatrixXf W_sigma = wiener_windows(prior, sigmas, Z);
  RowMajor a = RowMajor::Zero(D + 1, stride);
  a.topLeftCorner(D, n) = (W_sigma.colwise() - prior.mean.cast<float>()).array().colwise() / d.scale.array();
  a.block(D, 0, 1, n) = sigmas.array().log().matrix().transpose();
  const auto s = d.shape();
  for (size_t l = 0; l < s.size(); ++l) {
    RowMajor z(s[l].out, stride);
    mlp::dense_products(d.params.data() + s[l].w, s[l].out, s[l].in, a.data(), n, stride, z.data(), false);
    z.colwise() += Eigen::Map<const VectorXf>(d.params.data() + s[l].b, s[l].out);
    if (l + 1 < s.size())
      a = z.array() / (1.0f + (-z.array()).exp());
    else
      a = std::move(z);
  }
  return W_sigma + MatrixXf(a.leftCols(n)) * sigmas.asDiagonal();
}

}  // namespace

MatrixXf denoise_windows(const WindowDenoiser& d, const WindowPrior& prior, const VectorXf& sigmas, const MatrixXf& Z, DenoiserPass* pass) {
  if (d.empty() || prior.length != d.length || prior.joints != d.joints || Z.rows() != d.dimension())
    throw Error("window denoiser: windows of another shape than the denoiser's and the window prior's");
  if (!pass) return denoise_fast(d, prior, sigmas, Z);
  DenoiserPass& p = *pass;
  const int D = d.dimension();
  const Eigen::Index n = Z.cols();
  p.W_sigma = wiener_windows(prior, sigmas, Z);
  const auto s = d.shape();
  p.z.resize(s.size()), p.a.resize(s.size());
  MatrixXf& u = p.a[0];
  u.resize(D + 1, n);
  u.topRows(D) = (p.W_sigma.colwise() - prior.mean.cast<float>()).array().colwise() / d.scale.array();
  u.row(D) = sigmas.array().log().matrix().transpose();
  for (size_t l = 0; l < s.size(); ++l) {
    const Eigen::Map<const RowMajor> W(d.params.data() + s[l].w, s[l].out, s[l].in);
    const Eigen::Map<const VectorXf> b(d.params.data() + s[l].b, s[l].out);
    p.z[l].noalias() = W * p.a[l];
    p.z[l].colwise() += b;
    if (l + 1 < s.size()) silu(p.z[l], p.a[l + 1]);
  }
  p.out = p.W_sigma + p.z.back() * sigmas.asDiagonal();
  return p.out;
}

std::vector<Eigen::Vector3d> window_denoiser_filter(const WindowDenoiser& d, const WindowPrior& prior,
                                                    const std::vector<Eigen::Vector3d>& y, const std::vector<Eigen::Vector3d>& framing,
                                                    int T, double sigma, int stride) {
  const std::vector<WindowFrame> windows = window_frames(prior, framing.data(), T, stride);
  if (windows.empty()) return y;
  MatrixXf Z(d.dimension(), Eigen::Index(windows.size()));
  for (size_t k = 0; k < windows.size(); ++k) Z.col(Eigen::Index(k)) = window_coordinates(prior, windows[k], y.data()).cast<float>();
  const MatrixXf out = denoise_windows(d, prior, VectorXf::Constant(Z.cols(), float(sigma)), Z);
  return average_windows(
      prior, windows, [&](size_t k) -> Eigen::VectorXd { return out.col(Eigen::Index(k)).cast<double>(); }, y, T);
}

}  // namespace nrmf
