// The trainer: AdamW over the flat parameter vector, fast evaluator for forward/backward; under
// mpirun data-parallel, the gradient summed by a fixed tree.
#include "host/training/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>

#include "host/model/model.hpp"
#include "host/io/hdf5_file.hpp"
#include "host/io/text_file.hpp"
#include "host/training/score_matching.hpp"
#include "kernels/error.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/parallel/cluster.hpp"
#include "kernels/parallel/ordered_sum.hpp"
#include "kernels/parallel/thread_budget.hpp"

namespace nrmf {

void set_normalisation(mlp::FieldNet& net, const std::vector<float>& x, long n) {
  const int D = net.spec.input_size();
  std::vector<double> s(D, 0.0), s2(D, 0.0);
  for (long i = 0; i < n; ++i)
    for (int k = 0; k < D; ++k) {
      const double v = x[size_t(i) * D + k];
      s[k] += v;
      s2[k] += v * v;
    }
  for (int k = 0; k < D; ++k) {
    const double m = s[k] / double(n);
    const double var = std::max(0.0, s2[k] / double(n) - m * m);
    net.input_mean[k] = float(m);
    // A floor keeps near-constant inputs from being blown up into noise.
    net.input_scale[k] = float(std::max(std::sqrt(var), 1e-3));
  }
}

namespace {

// Rows per gradient leaf: two of the fast evaluator's 128-row gradient blocks, so two threads
// share a leaf.
constexpr int kLeafRows = 256;

struct Adam {
  std::vector<float> m, v;
};

void save_checkpoint(const std::string& path, const mlp::FieldNet& net, const Adam& a, int step, uint64_t seed) {
  io::AtomicOutput out(path);
  {
    h5::File h = h5::File::create(out.temp_path());
    h.set_attr("/", "format", "nrmf-checkpoint");
    h.set_attr("/", "step", double(step));
    h.set_attr("/", "seed", double(seed));
    NetIo::write(h, "/net", net);
    h.write("/adam_m", a.m, {long(a.m.size())});
    h.write("/adam_v", a.v, {long(a.v.size())});
  }
  out.commit();
}

int load_checkpoint(const std::string& path, mlp::FieldNet& net, Adam& a, uint64_t seed) {
  const h5::File h = h5::File::open(path);
  if (h.attr_string("/", "format") != "nrmf-checkpoint") throw Error(path + ": not an nrmf checkpoint");
  if (uint64_t(h.attr_double("/", "seed")) != seed) throw Error(path + ": checkpoint was made with another seed");
  mlp::FieldNet n = NetIo::read(h, "/net", path);
  if (!(n.spec == net.spec)) throw Error(path + ": checkpoint holds another architecture");
  std::vector<long> shape;
  a.m = h.read_floats("/adam_m", &shape);
  a.v = h.read_floats("/adam_v", &shape);
  if (a.m.size() != n.params.size() || a.v.size() != n.params.size()) throw Error(path + ": optimiser state has the wrong size");
  net = std::move(n);
  return int(h.attr_double("/", "step"));
}

}  // namespace

TrainStats train_field(mlp::FieldNet& net, const std::vector<float>& noisy_x, const std::vector<float>& noisy_t,
                       const std::vector<float>& clean_x, const TrainConfig& cfg,
                       const std::function<void(int, int, double, double)>& progress) {
  const int D = net.spec.input_size();
  const long nn = long(noisy_t.size()), nc = long(clean_x.size() / size_t(D));
  if (nn == 0 || nc == 0) throw Error("training needs noisy and clean samples");
  // Every rank draws the whole batch's rows and keeps its own.
  if (cfg.score_weight > 0) throw Error("score matching needs a batch filler that knows the noise");
  const BatchFiller fill = [&](int step, int row0, int row1, float* x, float* target, float*) {
    std::mt19937_64 rng(cfg.seed * 0x100000001B3ull + uint64_t(step));
    std::uniform_int_distribution<long> pn(0, nn - 1), pc(0, nc - 1);
    for (int i = 0; i < cfg.batch_noisy; ++i) {
      const long r = pn(rng);
      if (i < row0 || i >= row1) continue;
      std::copy_n(&noisy_x[size_t(r) * D], D, &x[size_t(i - row0) * D]);
      target[i - row0] = noisy_t[r];
    }
    for (int i = cfg.batch_noisy; i < cfg.batch_noisy + cfg.batch_clean; ++i) {
      const long r = pc(rng);
      if (i >= row0 && i < row1) std::copy_n(&clean_x[size_t(r) * D], D, &x[size_t(i - row0) * D]);
    }
  };
  return train_field(net, fill, cfg, progress);
}

TrainStats train_field(mlp::FieldNet& net, const BatchFiller& fill, const TrainConfig& cfg,
                       const std::function<void(int, int, double, double)>& progress) {
  const int D = net.spec.input_size();
  const auto t0 = std::chrono::steady_clock::now();
  const int ranks = parallel::cluster_size(), me = parallel::cluster_rank();
  TrainStats st;
  Adam adam{std::vector<float>(net.param_count(), 0.0f), std::vector<float>(net.param_count(), 0.0f)};
  int start = 0;
  std::error_code ec;
  // Rank 0 reads the checkpoint and hands it on, so the ranks need not share a file system.
  if (parallel::broadcast_flag(me == 0 && cfg.resume && !cfg.checkpoint.empty() && std::filesystem::exists(cfg.checkpoint, ec))) {
    if (me == 0) start = load_checkpoint(cfg.checkpoint, net, adam, cfg.seed);
    std::vector<float> p(net.params.begin(), net.params.end());
    parallel::broadcast_floats(p);
    std::copy(p.begin(), p.end(), net.params.begin());
    parallel::broadcast_floats(adam.m);
    parallel::broadcast_floats(adam.v);
    start = int(parallel::sum_over_ranks(me == 0 ? start : 0));
  }
  st.resumed_from = start;
  auto eval = mlp::make_fast_evaluator(net);
  // The global batch is cut into fixed leaves; this rank owns a contiguous run of them, and the
  // gradient is their fixed-tree sum (ordered_sum.hpp): the same weights for any rank count.
  const int B = cfg.batch_noisy + cfg.batch_clean;
  const int leaves = (B + kLeafRows - 1) / kLeafRows;
  const int leaf0 = parallel::leaf_begin(leaves, ranks, me), leaf1 = parallel::leaf_begin(leaves, ranks, me + 1);
  const int row0 = leaf0 * kLeafRows, row1 = std::min(B, leaf1 * kLeafRows), rows = row1 - row0;
  std::vector<float> x(size_t(std::max(rows, 1)) * D), f(std::max(rows, 1)), fb(std::max(rows, 1)), seed(std::max(rows, 1)),
      target(std::max(rows, 1)), grad(net.param_count());
  std::vector<double> leaf_loss(size_t(2 * (leaf1 - leaf0)));
  const bool score = cfg.score_weight > 0;
  // Score matching: the displacements, the input gradients, the two shifted copies of the noisy
  // rows and their seeds.
  const int noisy_rows = std::clamp(cfg.batch_noisy - row0, 0, rows);
  std::vector<float> disp(score ? size_t(std::max(noisy_rows, 1)) * D : 0);
  ScoreMatching matching;
  const double b1 = 0.9, b2 = 0.999, eps = 1e-8;
  double l1_sum = 0, clean_sum = 0, score_sum = 0;
  int window = 0;
  for (int step = start; step < cfg.steps; ++step) {
    parallel::adapt_threads();
    // The batch depends only on (seed, step), so a resumed run draws what the original would have.
    if (rows > 0) fill(step, row0, row1, x.data(), target.data(), score ? disp.data() : nullptr);
    if (rows > 0) eval->forward(x.data(), rows, f.data());
    const double score_loss_rows = score ? matching.prepare(*eval, x.data(), disp.data(), target.data(), noisy_rows, D,
                                                            cfg.score_weight / cfg.batch_noisy, cfg.score_step)
                                         : 0.0;
    std::fill(leaf_loss.begin(), leaf_loss.end(), 0.0);
    for (int i = 0; i < rows; ++i) {
      const int g = row0 + i;
      double* ll = &leaf_loss[size_t(2 * (g / kLeafRows - leaf0))];
      if (g < cfg.batch_noisy) {
        const double e = f[i] - target[i];
        ll[0] += std::abs(e);
        seed[i] = float(cfg.l1_weight * (e > 0 ? 1.0 : e < 0 ? -1.0 : 0.0) / cfg.batch_noisy);
      } else {
        ll[1] += f[i];
        seed[i] = float(cfg.clean_weight / cfg.batch_clean);
      }
    }
    parallel::ordered_allreduce(
        leaves, long(grad.size()),
        [&](int leaf, float* out) {
          std::fill(out, out + grad.size(), 0.0f);
          const int a = leaf * kLeafRows - row0, c = std::min(B, (leaf + 1) * kLeafRows) - row0 - a;
          eval->backward_params(&x[size_t(a) * D], c, &seed[size_t(a)], &fb[size_t(a)], out);
          if (score) matching.add_gradient(*eval, a, c, out);
        },
        grad.data());
    // The loss in leaf order too, so every rank reports the same numbers.
    const std::vector<double> losses = parallel::allgather_concat(leaf_loss);
    double l1 = 0, cl = 0;
    for (size_t i = 0; i + 1 < losses.size(); i += 2) l1 += losses[i], cl += losses[i + 1];
    const double progress_frac = double(step) / std::max(1, cfg.steps - 1);
    double lr = cfg.lr_min + 0.5 * (cfg.lr_max - cfg.lr_min) * (1 + std::cos(M_PI * progress_frac));
    if (step < cfg.warmup) lr *= double(step + 1) / cfg.warmup;
    const double c1 = 1 - std::pow(b1, step + 1), c2 = 1 - std::pow(b2, step + 1);
    for (size_t k = 0; k < grad.size(); ++k) {
      adam.m[k] = float(b1 * adam.m[k] + (1 - b1) * grad[k]);
      adam.v[k] = float(b2 * adam.v[k] + (1 - b2) * double(grad[k]) * grad[k]);
      const double upd = (adam.m[k] / c1) / (std::sqrt(adam.v[k] / c2) + eps) + cfg.weight_decay * net.params[k];
      net.params[k] = float(net.params[k] - lr * upd);
    }
    l1 /= cfg.batch_noisy;
    cl /= cfg.batch_clean;
    double score_loss = 0;
    if (score) {
      for (double v : parallel::allgather_concat(std::vector<double>{score_loss_rows})) score_loss += v;
      score_loss /= cfg.batch_noisy;
    }
    if (cfg.steps - step <= 100) {
      l1_sum += l1;
      clean_sum += cl;
      score_sum += score_loss;
      ++window;
    }
    if (step % 50 == 0) st.curve.push_back({double(step), l1, cl});
    if (progress) progress(step + 1, cfg.steps, l1, cl);
    if (me == 0 && !cfg.checkpoint.empty() && ((step + 1) % cfg.checkpoint_every == 0 || step + 1 == cfg.steps))
      save_checkpoint(cfg.checkpoint, net, adam, step + 1, cfg.seed);
  }
  for (float v : net.params)
    if (!std::isfinite(v)) throw Error("training diverged (non-finite weights); lower the learning rate");
  st.steps = cfg.steps;
  st.l1 = window ? l1_sum / window : 0;
  st.clean = window ? clean_sum / window : 0;
  st.score = window ? score_sum / window : 0;
  st.loss = cfg.l1_weight * st.l1 + cfg.clean_weight * st.clean;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return st;
}

}  // namespace nrmf
