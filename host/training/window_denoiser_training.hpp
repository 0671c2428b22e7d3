// Training of the window denoiser (kernels/priors/window_denoiser.hpp; docs/method.md
// "Trajectory fields: the score model") by denoising score matching: windows of the training
// trials, Gaussian noise of a log-uniform scale sigma per window, and the loss
// |D(z + sigma e, sigma) - z|^2 / sigma^2, the NRMF authors' (sigma s + e)^2 with s = (D - z~) / sigma^2.
#pragma once

#include <functional>

#include "host/dataset/dataset.hpp"
#include "kernels/priors/window_denoiser.hpp"

namespace nrmf {

struct WindowDenoiserTrainOptions {
  int hidden = 512, layers = 3;
  int steps = 3000, batch = 256;
  int stride = 2;    // frames between the training windows
  double lr = 1e-3;  // cosine to 1 % of it
  // From a capture's jitter to 15 cm, past the 4 cm of the denoising protocol.
  double sigma_min = 0.005, sigma_max = 0.15;
  bool mirror = true;  // every window's left-right mirror too
  uint64_t seed = 1;
};

struct WindowDenoiserTrainReport {
  long windows = 0;  // mirrors included
  double loss = 0;   // the last 100 steps' mean, per coordinate (1: no better than the noisy window)
  double seconds = 0;
};

// The loss mean over columns and coordinates of ((D(Z, sig) - Z0) / sig)^2 for clean windows Z0
// and their noisy copies Z at noise levels sig, and its gradient by the parameters (grad: params'
// size, overwritten).
double window_denoiser_loss(const WindowDenoiser& d, const WindowPrior& prior, const Eigen::MatrixXf& Z0, const Eigen::MatrixXf& Z,
                            const Eigen::VectorXf& sig, std::vector<float>* grad);

// On the training part's trials (with the held-out ones too when `with_held_out`, for an oracle);
// empty when there is no window prior or no training window. progress(step, steps, loss) every step.
WindowDenoiser train_window_denoiser(const std::vector<Trial>& trials, bool with_held_out, const WindowPrior& prior,
                                     const WindowDenoiserTrainOptions& o, WindowDenoiserTrainReport* report,
                                     const std::function<void(int, int, double)>& progress);

}  // namespace nrmf
