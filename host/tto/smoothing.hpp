// Temporal smoothing of joint positions (the baselines; also the denoiser's IK target):
// a Gaussian kernel of width sigma frames, clamped at the clip ends, Savitzky-Golay filtering and
// the window prior's Wiener filter.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "kernels/priors/window_denoiser.hpp"
#include "kernels/priors/window_prior.hpp"

namespace nrmf::tto {

std::vector<Eigen::Vector3d> gaussian_smooth(const std::vector<Eigen::Vector3d>& x, int frames, int joints, double sigma);

// The same over the seen samples only (visibility: frames x joints, 0 = hidden; empty: all seen), each output the
// kernel-weighted mean of the seen neighbours; a joint with none in reach keeps its input value.
std::vector<Eigen::Vector3d> masked_gaussian_smooth(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& visibility,
                                                    int frames, int joints, double sigma);

// Savitzky-Golay: at every frame, the value at that frame of the least-squares polynomial of
// degree `order` over the frames within `half_window` of it (the window shrinks at the clip ends,
// so the fit is one-sided there). Polynomials of degree <= order pass through unchanged.
std::vector<Eigen::Vector3d> savitzky_golay(const std::vector<Eigen::Vector3d>& x, int frames, int joints, int half_window, int order);

// The window prior's Wiener filter (window_prior_filter) of joints with white noise of variance
// noise_var per coordinate, each window framed on the joints Gaussian-smoothed by 2 frames (a
// noisy hip vector would turn the frames).
std::vector<Eigen::Vector3d> window_prior_smooth(const WindowPrior& prior, const std::vector<Eigen::Vector3d>& x, int frames,
                                                 double noise_var);
// The same windows and framing through the window denoiser (window_denoiser_filter, a window
// every frame) at noise sigma.
std::vector<Eigen::Vector3d> window_denoiser_smooth(const WindowDenoiser& d, const WindowPrior& prior,
                                                    const std::vector<Eigen::Vector3d>& x, int frames, double sigma);

}  // namespace nrmf::tto
