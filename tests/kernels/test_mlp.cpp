// Field network kernels: layout, parameter gradients of the CPU paths against the reference, and the
// reference's input and parameter gradients against central finite differences in double.
#include <gtest/gtest.h>
#include <omp.h>

#include <random>
#include <string>
#include <tuple>

#include "kernels/mlp/evaluator.hpp"
#include "kernels/mlp/evaluator_dispatch.hpp"
#include "random_net.hpp"

using namespace nrmf::mlp;

namespace {

// Softer than the default (beta 20) so finite differences see a smooth function.
FieldNet test_net(int in_dim, uint64_t seed) { return nrmf::test::random_net(in_dim, seed, 20.0f); }

std::vector<float> inputs(const FieldNet& n, int batch, uint64_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0f, 0.6f);
  std::vector<float> x(size_t(batch) * n.spec.input_size());
  for (auto& v : x) v = g(rng);
  return x;
}

}  // namespace

TEST(Mlp, LayoutAndParameterCount) {
  FieldNetSpec s;
  s.parents = modelled_parents();
  const FieldNet n = FieldNet::create(s, 1);
  // 21 encoders (12->16->8) + decoder 168->256->256->128->1.
  const size_t enc = 21 * ((12 * 16 + 16) + (16 * 8 + 8));
  const size_t dec = (168 * 256 + 256) + (256 * 256 + 256) + (256 * 128 + 128) + (128 + 1);
  EXPECT_EQ(n.param_count(), enc + dec);
  EXPECT_EQ(s.parents[0], -1);  // left_hip hangs off the (unmodelled) pelvis
  EXPECT_EQ(s.parents[3], 0);   // left_knee's parent is left_hip
}

// Training's parameter gradients (the tiled path of the fast evaluator, and the Eigen path it uses
// for a few samples) against the reference, at batches that leave partial vectors, chunks and
// blocks; values and input gradients of every backend are in test_parity.cpp.
TEST(Mlp, ParameterGradientsMatchReference) {
  for (int in_dim : {4, 7, 10}) {
    const FieldNet n = test_net(in_dim, 7 + in_dim);
    auto ref = make_reference_evaluator(n);
    auto fast = make_fast_evaluator(n);
    for (int batch : {1, 7, 17, 97, 129, 1000}) {
      const auto x = inputs(n, batch, 100 + batch);
      std::vector<float> fr(batch), ff(batch);
      std::vector<float> seed(batch);
      for (int i = 0; i < batch; ++i) seed[i] = (i % 3 == 0 ? -0.5f : 1.0f) / batch;
      std::vector<float> pr(n.param_count(), 0.0f), pf(n.param_count(), 0.0f);
      ref->backward_params(x.data(), batch, seed.data(), fr.data(), pr.data());
      fast->backward_params(x.data(), batch, seed.data(), ff.data(), pf.data());
      double d2 = 0, r2 = 0;
      for (size_t k = 0; k < pr.size(); ++k) {
        d2 += double(pf[k] - pr[k]) * (pf[k] - pr[k]);
        r2 += double(pr[k]) * pr[k];
      }
      // float32 sums over the batch and 256-wide layers: about 1e-6 relative, tenfold margin.
      EXPECT_LT(std::sqrt(d2 / r2), 1e-5) << "param grads, in_dim " << in_dim << " batch " << batch;
      // The values it returns are the forward pass's.
      for (int i = 0; i < batch; ++i) EXPECT_NEAR(ff[i], fr[i], 1e-4 * (1 + std::abs(fr[i]))) << i;
    }
  }
}

// The parameter gradients are summed in fixed 128-row blocks, so the thread count does not change
// a bit of them (data-parallel training compares 1 x 2 threads with 2 x 1).
TEST(Mlp, ParameterGradientsDoNotDependOnTheThreadCount) {
  const FieldNet n = test_net(7, 3);
  const int batch = 600;
  const auto x = inputs(n, batch, 9);
  std::vector<float> seed(batch);
  for (int i = 0; i < batch; ++i) seed[i] = (i % 5 == 0 ? -1.0f : 0.5f) / batch;
  std::vector<std::vector<float>> grads;
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    auto fast = make_fast_evaluator(n);
    std::vector<float> f(batch), g(n.param_count(), 0.0f);
    fast->backward_params(x.data(), batch, seed.data(), f.data(), g.data());
    grads.push_back(g);
  }
  omp_set_num_threads(omp_get_num_procs());
  EXPECT_EQ(grads[0], grads[1]);
  EXPECT_EQ(grads[0], grads[2]);
}

TEST(Mlp, ReferenceGradientsMatchFiniteDifferences) {
  const FieldNet n = test_net(7, 3);
  const int D = n.spec.input_size();
  const std::vector<double> p(n.params.begin(), n.params.end());
  std::vector<double> x(D);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 0.6);
  for (auto& v : x) v = g(rng);
  std::vector<double> gx(D), gp(p.size(), 0.0);
  const double f = reference_value(n, p.data(), x.data(), gx.data(), gp.data());
  EXPECT_GT(f, 0.0);
  const double h = 1e-6;
  double worst = 0;
  for (int k = 0; k < D; ++k) {
    auto xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    const double fd =
        (reference_value(n, p.data(), xp.data(), nullptr, nullptr) - reference_value(n, p.data(), xm.data(), nullptr, nullptr)) / (2 * h);
    worst = std::max(worst, std::abs(fd - gx[k]));
  }
  EXPECT_LT(worst, 1e-7);
  // Every layer type: a sample of weights and biases from the first encoder, a deep encoder,
  // and each decoder layer.
  std::vector<size_t> idx = {n.enc1[0].w, n.enc1[0].b, n.enc2[0].w + 5, n.enc1[20].w + 3, n.enc2[20].b + 1};
  for (const auto& v : n.dec) idx.insert(idx.end(), {v.w, v.w + size_t(v.in) * v.out / 2, v.b});
  worst = 0;
  for (size_t k : idx) {
    auto pp = p, pm = p;
    pp[k] += h;
    pm[k] -= h;
    const double fd =
        (reference_value(n, pp.data(), x.data(), nullptr, nullptr) - reference_value(n, pm.data(), x.data(), nullptr, nullptr)) / (2 * h);
    worst = std::max(worst, std::abs(fd - gp[k]));
  }
  EXPECT_LT(worst, 1e-7);
}

TEST(Mlp, OutputIsNonNegative) {
  const FieldNet n = test_net(4, 9);
  auto fast = make_fast_evaluator(n);
  const auto x = inputs(n, 500, 1);
  std::vector<float> f(500);
  fast->forward(x.data(), 500, f.data());
  for (float v : f) EXPECT_GE(v, 0.0f);
}

#ifndef NRMF_TILED_NATIVE
namespace nrmf::mlp {
namespace isa_generic {
void dense_products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed);
}
namespace isa_avx2 {
void dense_products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed);
}
namespace isa_avx512 {
void dense_products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed);
}
}  // namespace nrmf::mlp
#endif

// The tiled products the window prior runs on (dense_products) against plain double sums, at
// sizes that leave partial row tiles, partial sample vectors and partial chunks, both ways round;
// in a portable build every variant this CPU can run, not only the one the dispatch picks.
TEST(Mlp, DenseProductsMatchPlainSums) {
  using Products = void (*)(const float*, int, int, const float*, int, int, float*, bool);
  std::vector<std::pair<std::string, Products>> variants = {{"dispatched", &dense_products}};
#ifndef NRMF_TILED_NATIVE
  variants.emplace_back("generic", &isa_generic::dense_products);
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) variants.emplace_back("avx2", &isa_avx2::dense_products);
  if (std::string(tiled_kernel_isa()) == "avx512") variants.emplace_back("avx512", &isa_avx512::dense_products);
#endif
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  for (const auto& [name, products] : variants) {
    for (const auto& [M, K, S] : {std::tuple{1, 5, 3}, std::tuple{13, 37, 50}, std::tuple{71, 130, 128}, std::tuple{9, 16, 97}})
      for (bool transposed : {false, true}) {
        const int stride = (S + kProductAlign - 1) / kProductAlign * kProductAlign;
        const int in_rows = transposed ? M : K, out_rows = transposed ? K : M;
        std::vector<float> W(size_t(M) * K), in(size_t(in_rows) * stride), out(size_t(out_rows) * stride, 9.0f);
        for (float& x : W) x = u(rng);
        for (float& x : in) x = u(rng);
        products(W.data(), M, K, in.data(), S, stride, out.data(), transposed);
        double worst = 0;
        for (int r = 0; r < out_rows; ++r)
          for (int s = 0; s < S; ++s) {
            double want = 0;
            for (int k = 0; k < in_rows; ++k)
              want += double(transposed ? W[size_t(k) * K + r] : W[size_t(r) * K + k]) * in[size_t(k) * stride + s];
            worst = std::max(worst, std::abs(want - out[size_t(r) * stride + s]));
          }
        EXPECT_LT(worst, 1e-5 * std::sqrt(double(in_rows)))
            << name << ": " << M << " x " << K << " x " << S << (transposed ? " transposed" : "");
      }
  }
}
