// The learned window denoiser (docs/method.md "Trajectory fields: the score model"): over the
// window prior's canonical coordinates z of a 21-frame window, D(z, sigma) = W_sigma(z) +
// sigma g(u), u = ((W_sigma(z) - mean) / scale, log sigma), where W_sigma is the window prior's
// Wiener filter at noise sigma and g an MLP with SiLU. Trained by denoising score matching
// (host/training/window_denoiser_training), so (D - z) / sigma^2 is the score of the windows'
// density blurred by that noise, as the NRMF authors' temporal priors are trained.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "kernels/priors/window_prior.hpp"

namespace nrmf {

struct WindowDenoiser {
  int length = 0, joints = 22, hidden = 0, layers = 0;  // layers: hidden layers of g
  std::vector<float> params;                            // layer by layer: W (out x in, row-major), then b
  Eigen::VectorXf scale;                                // per coordinate of W_sigma(z) - mean
  bool empty() const { return length == 0; }
  int dimension() const { return length * joints * 3; }
  // Layer l's shape and place in params: in -> out, W at w, b at b. Inline: the model file's
  // reader (and its fuzzer, which links no network code) checks the weights against it.
  struct Layer {
    int in, out;
    size_t w, b;
  };
  std::vector<Layer> shape() const {
    std::vector<Layer> s;
    size_t at = 0;
    for (int l = 0; l <= layers; ++l) {
      const int in = l == 0 ? dimension() + 1 : hidden, out = l == layers ? dimension() : hidden;
      s.push_back({in, out, at, at + size_t(in) * out});
      at += size_t(in) * out + out;
    }
    return s;
  }
};

// Seeded weights (He-scaled, the output layer zero: a fresh denoiser is the Wiener filter).
WindowDenoiser make_window_denoiser(int length, int joints, int hidden, int layers, uint64_t seed);

// What one pass through g keeps for its backward pass (host/training): the inputs u and every
// layer's pre-activation and activation, feature-major (rows features, columns samples).
struct DenoiserPass {
  Eigen::MatrixXf W_sigma;            // dimension x n: the Wiener filter of each column
  std::vector<Eigen::MatrixXf> z, a;  // per layer: pre-activation and its input (a[0] = u)
  Eigen::MatrixXf out;                // dimension x n: D
};

// The Wiener filter of each column z of Z at its own sigma (sigmas: n).
Eigen::MatrixXf wiener_windows(const WindowPrior& prior, const Eigen::VectorXf& sigmas, const Eigen::MatrixXf& Z);
// D for n windows (columns of Z), each at its own sigma; pass (may be null) keeps the intermediates.
Eigen::MatrixXf denoise_windows(const WindowDenoiser& d, const WindowPrior& prior, const Eigen::VectorXf& sigmas, const Eigen::MatrixXf& Z,
                                DenoiserPass* pass = nullptr);

// A clip through D: the windows every `stride` frames (frames from `framing`), each denoised at
// sigma and averaged over the windows that hold each frame; frames no window holds come back as
// they are. y, framing: T x joints.
std::vector<Eigen::Vector3d> window_denoiser_filter(const WindowDenoiser& d, const WindowPrior& prior,
                                                    const std::vector<Eigen::Vector3d>& y, const std::vector<Eigen::Vector3d>& framing,
                                                    int T, double sigma, int stride);

}  // namespace nrmf
