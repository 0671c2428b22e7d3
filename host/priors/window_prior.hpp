// The window prior (kernels/priors/window_prior.hpp): estimated from the training trials'
// joint positions, with its HDF5 group /window_prior in the model file (docs/model-format.md).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "host/dataset/dataset.hpp"
#include "host/io/hdf5_file.hpp"
#include "kernels/priors/window_prior.hpp"

namespace nrmf {

// 21 frames and rank 128: on the validation windows (90 frames, 4 cm noise) the prior's Wiener
// filter alone, with no skeleton, reached 19.4, 17.2, 16.2, 15.9 mm at 5, 9, 15, 21 frames
// against 27.0 for the best Gaussian smoothing; at 21 frames rank 64, 128, 256 and the full
// covariance gave 17.5, 15.8, 15.9, 15.9 mm.
constexpr int kWindowPriorLength = 21, kWindowPriorRank = 128, kWindowPriorStride = 2;

// Calls visit(joint positions of the trial, window) for every window of `length` frames every
// `stride` frames of the training trials (the held-out ones too when `with_held_out`) that holds no
// frozen frame, trial by trial in order: the windows the window prior and the trajectory field
// learn from.
void for_each_training_window(const std::vector<Trial>& trials, bool with_held_out, int length, int stride,
                              const std::function<void(const std::vector<Eigen::Vector3d>&, const WindowFrame&)>& visit);

// Windows every `stride` frames of the trials of the split (both when `with_validation`), none
// holding a frozen frame. With no more windows than the rank it returns an empty prior (the tasks
// then run without it); throws nrmf::Error for a rank outside 1 .. dimension - 1.
WindowPrior estimate_window_prior(const std::vector<Trial>& trials, bool with_validation = false, int length = kWindowPriorLength,
                                  int rank = kWindowPriorRank, int stride = kWindowPriorStride, long* windows_used = nullptr);

void write_window_prior(h5::File& h, const WindowPrior& p);
// Validates shapes, finiteness, orthonormality and positive variances; errors name `what`.
WindowPrior read_window_prior(const h5::File& h, const std::string& what);

}  // namespace nrmf
