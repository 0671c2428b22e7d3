// Field training: AdamW with warm-up and cosine decay, mini-batches of noisy samples
// (L1 to their distance target) and clean data (pushed to zero), the NRDF loss; checkpoints and
// resume; deterministic for a seed (batches drawn from a per-step generator).
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "kernels/mlp/field_net.hpp"

namespace nrmf {

// The defaults are a quick run; the shipped model's recipe (6,000 steps, batch 2,048) is in its
// provenance (results/fields/training.json).
struct TrainConfig {
  int steps = 3000;                            // a few minutes a field on two cores
  int batch_noisy = 1024, batch_clean = 1024;  // half each of `nrmf train --batch`
  // Cosine from lr_max to lr_min after a linear warm-up: runs of thousands of steps, where NRDF's
  // constant 1e-4 is made for hundreds of thousands (not swept).
  double lr_max = 1e-3, lr_min = 1e-5;
  int warmup = 100;
  double weight_decay = 1e-4;                  // NRDF's (DESIGN §6)
  double l1_weight = 0.5, clean_weight = 0.1;  // NRDF: 0.5 L1(f(noisy), d) + 0.1 mean |f(clean)|
  // Denoising score matching on the noisy rows (a BatchFiller's, whose targets are the noise's RMS
  // sigma): score_weight times the mean over rows of |grad phi - delta|^2 / (D sigma^2), phi = D f^2 / 2
  // and delta the row's displacement, so that the gradient of phi points back to the clean sample.
  // Its parameter gradient is the central difference of two parameter-gradient passes at
  // x +- h v (v the loss's gradient in grad phi), h = score_step sigma sqrt(D) / |v|: at 5e-2 it
  // matches finite differences to 1e-3 (tests/host/training), at 1e-2 float cancellation costs more.
  double score_weight = 0, score_step = 5e-2;
  uint64_t seed = 0;
  std::string checkpoint;      // empty: no checkpoints
  int checkpoint_every = 250;  // a killed run loses at most this many steps (seconds of work)
  bool resume = false;
};

struct TrainStats {
  int steps = 0, resumed_from = 0;
  double loss = 0, l1 = 0, clean = 0, score = 0;  // means over the last 100 steps
  double seconds = 0;
  std::vector<std::array<double, 3>> curve;  // (step, l1, clean) every 50 steps
};

// Sets the input normalisation to the mean and standard deviation of x (n rows).
void set_normalisation(mlp::FieldNet& net, const std::vector<float>& x, long n);

// Writes rows [row0, row1) of step `step`'s batch (the first batch_noisy rows noisy, with their
// distance targets, then batch_clean clean ones) into x (raw features) and target, from the seed
// and the step alone, so that every rank and a resumed run draw the same batch.
// With TrainConfig::score_weight, `displacement` (rows x features) receives each noisy row's
// displacement from its clean sample (the rest is left alone); otherwise it is null.
using BatchFiller = std::function<void(int step, int row0, int row1, float* x, float* target, float* displacement)>;
TrainStats train_field(mlp::FieldNet& net, const BatchFiller& fill, const TrainConfig& cfg,
                       const std::function<void(int, int, double, double)>& progress);

// x rows are raw features (net.spec.input_size() each). progress(step, steps, l1, clean).
TrainStats train_field(mlp::FieldNet& net, const std::vector<float>& noisy_x, const std::vector<float>& noisy_target,
                       const std::vector<float>& clean_x, const TrainConfig& cfg,
                       const std::function<void(int, int, double, double)>& progress);

}  // namespace nrmf
