// The fast CPU path for field values, input gradients and training's parameter gradients
//: activations feature-major in chunks of 3 native vectors of samples, every
// dense layer one register-tiled loop (rows x 3 vectors, weights broadcast from their row-major
// storage) with bias and Softplus fused; weight gradients tiled rows x 2 vectors over samples.
// Its Vulkan counterparts: shaders/dense_*.comp (layers), encoder_*.comp (the encoder walk).
// Compiled once per instruction set (NRMF_ISA: avx512, avx2, generic or native; kernels/CMakeLists.txt)
// and chosen at run time by evaluator_dispatch.cpp; everything here has internal linkage but the
// entry points in nrmf::mlp::isa_<NRMF_ISA>: the evaluator, and dense_products (plain products on
// the same tiles, for the window prior).
#include <omp.h>
#include <immintrin.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstring>
#include <utility>
#include <vector>

#include "kernels/mlp/evaluator.hpp"

namespace nrmf::mlp {

namespace {

// One native vector of samples and register tiles sized to the register file: 32 zmm hold 8 rows
// x 3 vectors; 16 ymm 4 x 3, 16 xmm 3 x 3. GCC lowers a vector wider than the hardware's through
// the stack, and a tile that does not fit spills: AVX2 with 16-float vectors ran at 0.7x Eigen.
#if defined(__AVX512F__)
constexpr int kLanes = 16, kRows = 8, kWgradRows = 8;
#elif defined(__AVX2__)
constexpr int kLanes = 8, kRows = 4, kWgradRows = 6;
#else
constexpr int kLanes = 4, kRows = 3, kWgradRows = 6;
#endif
constexpr int kWgradVectors = 2;  // columns per weight-gradient tile: 2 vectors
typedef float V __attribute__((vector_size(4 * kLanes)));
typedef int VI __attribute__((vector_size(4 * kLanes)));
constexpr int kMaxVectors = 3;  // samples per chunk: 48 with AVX-512, 24 with AVX2
constexpr int kFewSamples = 4;  // training hands batches this small to the Eigen path
// Values and input gradients of batches this small go one sample at a time: 19 us each against
// 66 us for one vector of up to 16 samples (AVX-512, the shipped pose field, bench_fields).
constexpr int kSingleSamples = 3;

inline V load(const float* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, V v) { std::memcpy(p, &v, sizeof v); }
// A broadcast the compiler can fold into the FMA (V{} + x would add a zero first).
template <size_t... L>
inline V splat_lanes(float x, std::index_sequence<L...>) {
  return V{((void)L, x)...};
}
inline V splat(float x) { return splat_lanes(x, std::make_index_sequence<kLanes>{}); }

// out[r][n] = sum_k W[(row0 + r) * ld + k] * in[k][n] for R rows, NV vectors of samples; rows of
// `in` and `out` are `stride` floats apart. Bias is added when given.
template <int R, int NV>
inline void tile_forward(const float* W, int ld, int K, const float* bias, const float* in, int stride, float* out) {
  V acc[R][NV];
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < NV; ++v) acc[r][v] = splat(bias ? bias[r] : 0.0f);
  for (int k = 0; k < K; ++k) {
    V x[NV];
    for (int v = 0; v < NV; ++v) x[v] = load(in + size_t(k) * stride + v * kLanes);
    for (int r = 0; r < R; ++r) {
      const V w = splat(W[size_t(r) * ld + k]);
      for (int v = 0; v < NV; ++v) acc[r][v] += w * x[v];
    }
  }
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < NV; ++v) store(out + size_t(r) * stride + v * kLanes, acc[r][v]);
}

// out[r][n] = (sum_o W[o * ld + col0 + r] * g[o][n]) * slope[r][n] (slope may be null): the
// transposed product of the backward pass, reading the same row-major weights.
template <int R, int NV>
inline void tile_backward(const float* W, int ld, int M, const float* g, int stride, const float* slope, float* out) {
  V acc[R][NV] = {};
  for (int o = 0; o < M; ++o) {
    V x[NV];
    for (int v = 0; v < NV; ++v) x[v] = load(g + size_t(o) * stride + v * kLanes);
    const float* wr = W + size_t(o) * ld;
    for (int r = 0; r < R; ++r) {
      const V w = splat(wr[r]);
      for (int v = 0; v < NV; ++v) acc[r][v] += w * x[v];
    }
  }
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < NV; ++v) {
      const size_t at = size_t(r) * stride + v * kLanes;
      store(out + at, slope ? acc[r][v] * load(slope + at) : acc[r][v]);
    }
}

template <int NV>
void dense_forward_nv(const float* W, const float* b, int M, int K, const float* in, int stride, float* out) {
  auto rows = [&]<int R>(int o) { tile_forward<R, NV>(W + size_t(o) * K, K, K, b + o, in, stride, out + size_t(o) * stride); };
  int o = 0;
  for (; o + kRows <= M; o += kRows) rows.template operator()<kRows>(o);
  for (; o + 2 <= M; o += 2) rows.template operator()<2>(o);
  for (; o < M; ++o) rows.template operator()<1>(o);
}

template <int NV>
void dense_backward_nv(const float* W, int M, int K, const float* g, int stride, const float* slope, float* out) {
  auto cols = [&]<int R>(int k) {
    tile_backward<R, NV>(W + k, K, M, g, stride, slope ? slope + size_t(k) * stride : nullptr, out + size_t(k) * stride);
  };
  int k = 0;
  for (; k + kRows <= K; k += kRows) cols.template operator()<kRows>(k);
  for (; k + 2 <= K; k += 2) cols.template operator()<2>(k);
  for (; k < K; ++k) cols.template operator()<1>(k);
}

// Rows [r0, r1) of out = W in (transposed: out = W^T in) for one chunk of NV vectors of samples;
// W is row-major M x K, in and out hold one row per feature, `stride` floats apart.
template <int NV>
void product_rows(const float* W, int M, int K, const float* in, int stride, float* out, bool transposed, int r0, int r1) {
  auto rows = [&]<int R>(int o) {
    if (transposed)
      tile_backward<R, NV>(W + o, K, M, in, stride, nullptr, out + size_t(o) * stride);
    else
      tile_forward<R, NV>(W + size_t(o) * K, K, K, nullptr, in, stride, out + size_t(o) * stride);
  };
  int o = r0;
  for (; o + kRows <= r1; o += kRows) rows.template operator()<kRows>(o);
  for (; o + 2 <= r1; o += 2) rows.template operator()<2>(o);
  for (; o < r1; ++o) rows.template operator()<1>(o);
}

// The threads split the output's rows, one row tile at a time; each tile walks every sample chunk.
void products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed) {
  const int outer = transposed ? K : M, block = kRows, blocks = (outer + block - 1) / block;
  constexpr int kChunk = kLanes * kMaxVectors;
#pragma omp parallel for schedule(static) if (blocks > 1 && size_t(M) * K * S > 100000)
  for (int b = 0; b < blocks; ++b) {
    const int r0 = b * block, r1 = std::min(outer, r0 + block);
    for (int s = 0; s < S; s += kChunk) {
      const int nv = std::min(kMaxVectors, (S - s + kLanes - 1) / kLanes);
      if (nv == 3)
        product_rows<3>(W, M, K, in + s, stride, out + s, transposed, r0, r1);
      else if (nv == 2)
        product_rows<2>(W, M, K, in + s, stride, out + s, transposed, r0, r1);
      else
        product_rows<1>(W, M, K, in + s, stride, out + s, transposed, r0, r1);
    }
  }
}

// The first n lanes from p, zeros after: one masked load where the instruction set has it.
inline V load_n(const float* p, int n) {
#if defined(__AVX512F__)
  return (V)_mm512_maskz_loadu_ps(__mmask16((1u << n) - 1), p);
#elif defined(__AVX2__)
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  return (V)_mm256_maskload_ps(p, _mm256_cmpgt_epi32(_mm256_set1_epi32(n), lanes));
#else
  V v = {};
  std::memcpy(&v, p, sizeof(float) * size_t(n));
  return v;
#endif
}
inline void store_n(float* p, V v, int n) { std::memcpy(p, &v, sizeof(float) * size_t(n)); }

// dW[r][c] += sum_s dz[r][s] * inT[s][c] for R rows (ld apart) and the first `width` <= kLanes NK
// columns: samples run down the k loop, so the tile is broadcast x vector like tile_forward and
// needs no horizontal sums. inT rows are Kp floats apart and zero-padded to whole vectors.
template <int R, int NK>
inline void tile_wgrad(float* dW, int ld, int width, const float* dz, int S, const float* inT, int Kp) {
  V acc[R][NK];
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < NK; ++v) {
      const int n = std::min(kLanes, width - v * kLanes);
      acc[r][v] = n == kLanes ? load(dW + size_t(r) * ld + v * kLanes) : load_n(dW + size_t(r) * ld + v * kLanes, n);
    }
  for (int s = 0; s < S; ++s) {
    V x[NK];
    for (int v = 0; v < NK; ++v) x[v] = load(inT + size_t(s) * Kp + v * kLanes);
    for (int r = 0; r < R; ++r) {
      const V w = splat(dz[size_t(r) * S + s]);
      for (int v = 0; v < NK; ++v) acc[r][v] += w * x[v];
    }
  }
  for (int r = 0; r < R; ++r)
    for (int v = 0; v < NK; ++v) {
      const int n = std::min(kLanes, width - v * kLanes);
      if (n == kLanes)
        store(dW + size_t(r) * ld + v * kLanes, acc[r][v]);
      else
        store_n(dW + size_t(r) * ld + v * kLanes, acc[r][v], n);
    }
}

// A layer's parameter gradients over one chunk: dW (M x K, row-major) += dz in^T, db += dz 1, with
// dz (M x S) and in (K x S) feature-major. The padding lanes of dz are zero (their seeds are).
void layer_wgrad(const float* dz, int M, const float* in, int K, int S, float* dW, float* db, std::vector<float>& t) {
  const int Kp = (K + kLanes - 1) / kLanes * kLanes;
  t.assign(size_t(S) * Kp, 0.0f);
  for (int k = 0; k < K; ++k)
    for (int s = 0; s < S; ++s) t[size_t(s) * Kp + k] = in[size_t(k) * S + s];
  auto rows = [&]<int R>(int o) {
    for (int k0 = 0; k0 < K; k0 += kWgradVectors * kLanes) {
      const int width = std::min(kWgradVectors * kLanes, K - k0);
      if (width > kLanes)
        tile_wgrad<R, kWgradVectors>(dW + size_t(o) * K + k0, K, width, dz + size_t(o) * S, S, t.data() + k0, Kp);
      else
        tile_wgrad<R, 1>(dW + size_t(o) * K + k0, K, width, dz + size_t(o) * S, S, t.data() + k0, Kp);
    }
  };
  int o = 0;
  for (; o + kWgradRows <= M; o += kWgradRows) rows.template operator()<kWgradRows>(o);
  for (; o + 4 <= M; o += 4) rows.template operator()<4>(o);
  for (; o < M; ++o) rows.template operator()<1>(o);
  for (int r = 0; r < M; ++r) {
    float sum = 0;
    for (int s = 0; s < S; ++s) sum += dz[size_t(r) * S + s];
    db[r] += sum;
  }
}

// exp(x) for x in [-87, 0]: x = n ln2 + r with |r| <= ln2 / 2, a degree-7 polynomial in r (the
// Cephes expf coefficients), 2^n from the exponent bits.
inline V exp_nonpositive(V x) {
  const V n = (x * 1.44269504f + 12582912.0f) - 12582912.0f;  // round to nearest
  const V r = (x - n * 0.693359375f) - n * -2.12194440e-4f;
  V p = V{} + 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  p = p * r * r + r + 1.0f;
  const VI bits = (__builtin_convertvector(n, VI) + 127) << 23;
  return p * (V)bits;
}

// 1 / x for x in [1, 6]: the 14-bit hardware estimate and one Newton step where AVX-512 exists.
inline V reciprocal(V x) {
#ifdef __AVX512F__
  // The zero-masked form: the plain one starts from _mm512_undefined_ps, which GCC 12 reports as
  // maybe-uninitialized (GCC bug 105593); every lane is computed either way.
  const V r = (V)_mm512_maskz_rcp14_ps(0xFFFF, (__m512)x);  // vector casts keep the bits
  return r * (2.0f - x * r);
#else
  return 1.0f / x;
#endif
}

// a = softplus_beta(z) over z's storage, s = sigmoid(beta z), the slope the backward pass needs:
// with e = exp(-|beta z|), log1p(e) = 2 atanh(e / (2 + e)) by its odd series (e / (2 + e) <= 1/3,
// seven terms reach float precision, and small e keeps its bits), one division for both.
void activate(float* z, float* slope, size_t count, float beta) {
  const float inv_beta = 1.0f / beta;
  for (size_t i = 0; i < count; i += kLanes) {
    const V t = load(z + i) * beta;
    V m = t < 0 ? t : -t;
    m = m < -87.0f ? V{} - 87.0f : m;  // keeps e a normal float
    const V e = exp_nonpositive(m);
    const V d = reciprocal((1.0f + e) * (2.0f + e));
    const V inv = (2.0f + e) * d, u = e * (1.0f + e) * d, u2 = u * u;
    store(slope + i, t >= 0 ? inv : e * inv);
    V series = V{} + 1.0f / 13;
    for (float c : {1.0f / 11, 1.0f / 9, 1.0f / 7, 1.0f / 5, 1.0f / 3, 1.0f}) series = series * u2 + c;
    store(z + i, ((t > 0 ? t : V{}) + 2.0f * u * series) * inv_beta);
  }
}

// Softplus tails (exp(-|beta z|) for large |z|) produce subnormal floats, which cost the FPU a
// hundred cycles each; flushing them to zero changes values by less than 1e-38.
class FlushDenormals {
 public:
  FlushDenormals() : saved_(_mm_getcsr()) { _mm_setcsr(saved_ | 0x8040); }
  ~FlushDenormals() { _mm_setcsr(saved_); }

 private:
  unsigned saved_;
};

// One sample (the batch-1 path): a layer's matrix-vector product reads each weight once, with no
// sample lanes to fill. Forward: out = W x + b as dot products over W's rows, four rows at a time,
// each summed across its lanes at the end. Backward: out = (W^T g) * slope as rows of W scaled by
// g and added, in the order tile_backward adds them.
// The lanes' sum by halving (log2 kLanes shuffles and adds; _mm512_reduce_add_ps trips GCC 12's
// maybe-uninitialized warning, bug 105593).
inline float lane_sum(V v) {
#if defined(__AVX512F__)
  v += __builtin_shufflevector(v, v, 8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7);
  v += __builtin_shufflevector(v, v, 4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11);
  v += __builtin_shufflevector(v, v, 2, 3, 0, 1, 6, 7, 4, 5, 10, 11, 8, 9, 14, 15, 12, 13);
  v += __builtin_shufflevector(v, v, 1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14);
#elif defined(__AVX2__)
  v += __builtin_shufflevector(v, v, 4, 5, 6, 7, 0, 1, 2, 3);
  v += __builtin_shufflevector(v, v, 2, 3, 0, 1, 6, 7, 4, 5);
  v += __builtin_shufflevector(v, v, 1, 0, 3, 2, 5, 4, 7, 6);
#else
  v += __builtin_shufflevector(v, v, 2, 3, 0, 1);
  v += __builtin_shufflevector(v, v, 1, 0, 3, 2);
#endif
  return v[0];
}

void vector_forward(const float* W, const float* b, int M, int K, const float* x, float* out) {
  const int full = K / kLanes * kLanes, rest = K - full;
  const V xr = rest ? load_n(x + full, rest) : V{};
  int o = 0;
  for (; o + 4 <= M; o += 4) {
    const float* w = W + size_t(o) * K;
    V a0 = {}, a1 = {}, a2 = {}, a3 = {};
    for (int k = 0; k < full; k += kLanes) {
      const V xk = load(x + k);
      a0 += load(w + k) * xk, a1 += load(w + K + k) * xk, a2 += load(w + 2 * K + k) * xk, a3 += load(w + 3 * K + k) * xk;
    }
    if (rest) {
      a0 += load_n(w + full, rest) * xr, a1 += load_n(w + K + full, rest) * xr;
      a2 += load_n(w + 2 * K + full, rest) * xr, a3 += load_n(w + 3 * K + full, rest) * xr;
    }
    out[o] = b[o] + lane_sum(a0), out[o + 1] = b[o + 1] + lane_sum(a1), out[o + 2] = b[o + 2] + lane_sum(a2);
    out[o + 3] = b[o + 3] + lane_sum(a3);
  }
  for (; o < M; ++o) {
    const float* w = W + size_t(o) * K;
    V a = {};
    for (int k = 0; k < full; k += kLanes) a += load(w + k) * load(x + k);
    if (rest) a += load_n(w + full, rest) * xr;
    out[o] = b[o] + lane_sum(a);
  }
}

// out (K floats, padded to whole vectors) = (W^T g) * slope, slope may be null.
void vector_backward(const float* W, int M, int K, const float* g, const float* slope, float* out) {
  const int nv = (K + kLanes - 1) / kLanes, full = K / kLanes;
  constexpr int kBlock = 8;  // vectors of outputs held in registers while the rows stream past
  for (int v0 = 0; v0 < nv; v0 += kBlock) {
    const int v1 = std::min(nv, v0 + kBlock);
    V acc[kBlock] = {};
    for (int o = 0; o < M; ++o) {
      const float* w = W + size_t(o) * K;
      const V go = splat(g[o]);
      for (int v = v0; v < v1; ++v) acc[v - v0] += (v < full ? load(w + v * kLanes) : load_n(w + v * kLanes, K - v * kLanes)) * go;
    }
    for (int v = v0; v < v1; ++v) store(out + v * kLanes, slope ? acc[v - v0] * load(slope + v * kLanes) : acc[v - v0]);
  }
}

// One chunk's buffers, feature-major with `stride` = kLanes * vectors floats per row.
struct Work {
  std::vector<float> xn, u, hcat, hslope, e1, e1s, dec, decs, g0, g1, du, t;
};

// The batch-1 path's buffers, every one padded to whole vectors.
struct One {
  std::vector<float> xn, u, e1, e1s, hcat, hslope, dec, decs, g0, g1, du, dz1, h, hs;
};

// Rows per parameter-gradient block: each block is summed in a fixed order and the blocks in
// block order, so the gradient does not depend on the thread count (training relies on it).
constexpr int kParamBlock = 128;

class TiledEvaluator final : public FieldEvaluator {
 public:
  explicit TiledEvaluator(const FieldNet& n) : n_(n), eigen_(make_eigen_evaluator(n)) {
    const FieldNetSpec& s = n.spec;
    for (int h : s.dec_hidden) widest_ = std::max(widest_, h);
    widest_ = std::max(widest_, s.joints * s.enc_out);
  }
  const char* name() const override { return "cpu"; }

  void forward(const float* x, int batch, float* f) override { run(x, batch, f, nullptr); }
  void forward_grad(const float* x, int batch, float* f, float* dfdx) override { run(x, batch, f, dfdx); }
  // Training: the register-tiled passes with the weight gradients tiled too.
  void backward_params(const float* x, int batch, const float* dl_df, float* f, float* grad) override {
    if (batch <= kFewSamples) {
      eigen_->backward_params(x, batch, dl_df, f, grad);
      return;
    }
    const size_t P = n_.param_count();
    const int blocks = (batch + kParamBlock - 1) / kParamBlock;
    const int threads = std::max(1, std::min(omp_get_max_threads(), blocks));
    if (int(work_.size()) < threads) work_.resize(size_t(threads));
    // Kept between calls: fresh megabytes each training step would cost page faults.
    block_grads_.assign(size_t(blocks) * P, 0.0f);
    auto block = [&](Work& w, int b) {
      const int i0 = b * kParamBlock, i1 = std::min(batch, i0 + kParamBlock);
      range(w, x, i0, i1, f, nullptr, dl_df, &block_grads_[size_t(b) * P]);
    };
    if (threads == 1) {
      for (int b = 0; b < blocks; ++b) block(work_[0], b);
    } else {
#pragma omp parallel num_threads(threads)
      {
        Work& w = work_[size_t(omp_get_thread_num())];
#pragma omp for schedule(static)
        for (int b = 0; b < blocks; ++b) block(w, b);
      }
    }
    for (int b = 0; b < blocks; ++b) {
      const float* src = &block_grads_[size_t(b) * P];
      for (size_t k = 0; k < P; ++k) grad[k] += src[k];
    }
  }

 private:
  const float* P(size_t off) const { return n_.params.data() + off; }

  // With pg: training mode, seeds dl/df per sample and the parameter gradients added into pg.
  template <int NV>
  void chunk(Work& w, const float* x, int count, float* f, float* dfdx, const float* seed, float* pg) const {
    constexpr int S = NV * kLanes;
    const FieldNetSpec& s = n_.spec;
    const int J = s.joints, I = s.in_dim, F = s.enc_out, H = s.enc_hidden, D = s.input_size();
    const float beta = s.beta;
    const size_t L = n_.dec.size();
    w.xn.assign(size_t(D) * S, 0.0f);
    for (int i = 0; i < count; ++i)
      for (int k = 0; k < D; ++k) w.xn[size_t(k) * S + i] = (x[size_t(i) * D + k] - n_.input_mean[k]) / n_.input_scale[k];
    w.u.resize(size_t(J) * (I + F) * S);
    w.e1.resize(size_t(J) * H * S), w.e1s.resize(w.e1.size());
    w.hcat.resize(size_t(J) * F * S), w.hslope.resize(w.hcat.size());
    for (int j = 0; j < J; ++j) {
      float* u = &w.u[size_t(j) * (I + F) * S];
      std::memcpy(u, &w.xn[size_t(j) * I * S], sizeof(float) * I * S);
      if (s.parents[j] >= 0)
        std::memcpy(u + size_t(I) * S, &w.hcat[size_t(s.parents[j]) * F * S], sizeof(float) * F * S);
      else
        std::memset(u + size_t(I) * S, 0, sizeof(float) * F * S);
      const LayerView &l1 = n_.enc1[j], &l2 = n_.enc2[j];
      float* e1 = &w.e1[size_t(j) * H * S];
      dense_forward_nv<NV>(P(l1.w), P(l1.b), l1.out, l1.in, u, S, e1);
      activate(e1, &w.e1s[size_t(j) * H * S], size_t(H) * S, beta);
      float* h = &w.hcat[size_t(j) * F * S];
      dense_forward_nv<NV>(P(l2.w), P(l2.b), l2.out, l2.in, e1, S, h);
      activate(h, &w.hslope[size_t(j) * F * S], size_t(F) * S, beta);
    }
    w.dec.resize(L * widest_ * S), w.decs.resize(w.dec.size());
    const float* in = w.hcat.data();
    for (size_t l = 0; l < L; ++l) {
      const LayerView& v = n_.dec[l];
      float* out = &w.dec[l * widest_ * S];
      dense_forward_nv<NV>(P(v.w), P(v.b), v.out, v.in, in, S, out);
      activate(out, &w.decs[l * widest_ * S], size_t(v.out) * S, beta);
      in = out;
    }
    for (int i = 0; i < count; ++i) f[i] = in[i];
    if (!dfdx && !pg) return;

    // Backward: g holds dL/dz of the layer above (slope applied), din that of its input.
    w.g0.assign(size_t(widest_) * S, 0.0f), w.g1.resize(size_t(widest_) * S);
    // The seed times the output slope: 1 for input gradients, dl/df in training, where the
    // padding lanes get 0 so they add nothing to the parameter gradients.
    for (int i = 0; i < S; ++i) w.g0[i] = (pg ? (i < count ? seed[i] : 0.0f) : 1.0f) * w.decs[(L - 1) * widest_ * S + i];
    float *g = w.g0.data(), *din = w.g1.data();
    for (size_t l = L; l-- > 1;) {
      const LayerView& v = n_.dec[l];
      if (pg) layer_wgrad(g, v.out, &w.dec[(l - 1) * widest_ * S], v.in, S, pg + v.w, pg + v.b, w.t);
      dense_backward_nv<NV>(P(v.w), v.out, v.in, g, S, &w.decs[(l - 1) * widest_ * S], din);
      std::swap(g, din);
    }
    // dL/dh (encoder outputs, before their slope); children add into their parents below.
    float* dh = din;
    if (pg) layer_wgrad(g, n_.dec[0].out, w.hcat.data(), n_.dec[0].in, S, pg + n_.dec[0].w, pg + n_.dec[0].b, w.t);
    dense_backward_nv<NV>(P(n_.dec[0].w), n_.dec[0].out, n_.dec[0].in, g, S, nullptr, dh);
    w.du.resize(size_t(I + F) * S + size_t(H) * S);
    float* dz1 = &w.du[size_t(I + F) * S];
    float* du = w.du.data();
    for (int j = J; j-- > 0;) {
      float* dz2 = dh + size_t(j) * F * S;
      const float* sl = &w.hslope[size_t(j) * F * S];
      for (int k = 0; k < F * S; ++k) dz2[k] *= sl[k];
      const LayerView &l1 = n_.enc1[j], &l2 = n_.enc2[j];
      if (pg) layer_wgrad(dz2, l2.out, &w.e1[size_t(j) * H * S], l2.in, S, pg + l2.w, pg + l2.b, w.t);
      dense_backward_nv<NV>(P(l2.w), l2.out, l2.in, dz2, S, &w.e1s[size_t(j) * H * S], dz1);
      if (pg) layer_wgrad(dz1, l1.out, &w.u[size_t(j) * (I + F) * S], l1.in, S, pg + l1.w, pg + l1.b, w.t);
      if (!dfdx && s.parents[j] < 0) continue;  // training needs no input gradient at a root
      dense_backward_nv<NV>(P(l1.w), l1.out, l1.in, dz1, S, nullptr, du);
      if (dfdx)
        for (int k = 0; k < I; ++k)
          for (int i = 0; i < count; ++i) dfdx[size_t(i) * D + j * I + k] = du[size_t(k) * S + i] / n_.input_scale[j * I + k];
      if (s.parents[j] >= 0) {
        float* dp = dh + size_t(s.parents[j]) * F * S;
        for (int k = 0; k < F * S; ++k) dp[k] += du[size_t(I) * S + k];
      }
    }
  }

  static size_t padded(size_t n) { return (n + kLanes - 1) / kLanes * kLanes; }

  // One sample through vector_forward and vector_backward (the batched chunks' layer order).
  void sample(const float* x, float* f, float* dfdx) const {
    const FlushDenormals ftz;
    const FieldNetSpec& s = n_.spec;
    const int J = s.joints, I = s.in_dim, F = s.enc_out, H = s.enc_hidden, D = s.input_size();
    const float beta = s.beta;
    const size_t L = n_.dec.size(), wide = padded(size_t(widest_));
    One& w = one_;
    if (w.xn.empty()) {
      w.xn.assign(padded(size_t(D)), 0.0f), w.u.assign(size_t(J) * padded(size_t(I + F)), 0.0f);
      w.e1.assign(size_t(J) * padded(size_t(H)), 0.0f), w.e1s.assign(w.e1.size(), 0.0f);
      w.hcat.assign(padded(size_t(J) * F), 0.0f), w.hslope.assign(w.hcat.size(), 0.0f);
      w.dec.assign(L * wide, 0.0f), w.decs.assign(w.dec.size(), 0.0f);
      w.g0.assign(wide, 0.0f), w.g1.assign(wide, 0.0f), w.du.assign(padded(size_t(I + F)), 0.0f), w.dz1.assign(padded(size_t(H)), 0.0f);
      w.h.assign(padded(size_t(F)), 0.0f), w.hs.assign(padded(size_t(F)), 0.0f);
    }
    for (int k = 0; k < D; ++k) w.xn[size_t(k)] = (x[k] - n_.input_mean[k]) / n_.input_scale[k];
    const size_t U = padded(size_t(I + F)), Hp = padded(size_t(H));
    for (int j = 0; j < J; ++j) {
      float* u = &w.u[size_t(j) * U];
      std::memcpy(u, &w.xn[size_t(j) * I], sizeof(float) * I);
      if (s.parents[j] >= 0)
        std::memcpy(u + I, &w.hcat[size_t(s.parents[j]) * F], sizeof(float) * F);
      else
        std::memset(u + I, 0, sizeof(float) * F);
      const LayerView &l1 = n_.enc1[j], &l2 = n_.enc2[j];
      float* e1 = &w.e1[size_t(j) * Hp];
      vector_forward(P(l1.w), P(l1.b), l1.out, l1.in, u, e1);
      activate(e1, &w.e1s[size_t(j) * Hp], Hp, beta);
      // Encoder outputs sit side by side; a joint's F values may share a vector with the next
      // joint's, so each is activated in scratch and copied.
      vector_forward(P(l2.w), P(l2.b), l2.out, l2.in, e1, w.h.data());
      activate(w.h.data(), w.hs.data(), w.h.size(), beta);
      std::memcpy(&w.hcat[size_t(j) * F], w.h.data(), sizeof(float) * F);
      std::memcpy(&w.hslope[size_t(j) * F], w.hs.data(), sizeof(float) * F);
    }
    const float* in = w.hcat.data();
    for (size_t l = 0; l < L; ++l) {
      const LayerView& v = n_.dec[l];
      float* out = &w.dec[l * wide];
      vector_forward(P(v.w), P(v.b), v.out, v.in, in, out);
      activate(out, &w.decs[l * wide], padded(size_t(v.out)), beta);
      in = out;
    }
    *f = in[0];
    if (!dfdx) return;

    float *g = w.g0.data(), *din = w.g1.data();
    g[0] = w.decs[(L - 1) * wide];
    for (size_t l = L; l-- > 1;) {
      const LayerView& v = n_.dec[l];
      vector_backward(P(v.w), v.out, v.in, g, &w.decs[(l - 1) * wide], din);
      std::swap(g, din);
    }
    float* dh = din;
    vector_backward(P(n_.dec[0].w), n_.dec[0].out, n_.dec[0].in, g, nullptr, dh);
    for (int j = J; j-- > 0;) {
      float* dz2 = dh + size_t(j) * F;
      for (int k = 0; k < F; ++k) dz2[k] *= w.hslope[size_t(j) * F + k];
      const LayerView &l1 = n_.enc1[j], &l2 = n_.enc2[j];
      vector_backward(P(l2.w), l2.out, l2.in, dz2, &w.e1s[size_t(j) * Hp], w.dz1.data());
      vector_backward(P(l1.w), l1.out, l1.in, w.dz1.data(), nullptr, w.du.data());
      for (int k = 0; k < I; ++k) dfdx[j * I + k] = w.du[size_t(k)] / n_.input_scale[j * I + k];
      if (s.parents[j] >= 0) {
        float* dp = dh + size_t(s.parents[j]) * F;
        for (int k = 0; k < F; ++k) dp[k] += w.du[size_t(I + k)];
      }
    }
  }

  // Samples [i0, i1) in chunks of kMaxVectors vectors, the last one narrower.
  void range(Work& w, const float* x, int i0, int i1, float* f, float* dfdx, const float* seed = nullptr, float* pg = nullptr) const {
    const FlushDenormals ftz;
    const int D = n_.spec.input_size();
    for (int i = i0; i < i1; i += kMaxVectors * kLanes) {
      const int c = std::min(kMaxVectors * kLanes, i1 - i), nv = (c + kLanes - 1) / kLanes;
      const float* xi = x + size_t(i) * D;
      float* di = dfdx ? dfdx + size_t(i) * D : nullptr;
      const float* si = seed ? seed + i : nullptr;
      if (nv == 3)
        chunk<3>(w, xi, c, f + i, di, si, pg);
      else if (nv == 2)
        chunk<2>(w, xi, c, f + i, di, si, pg);
      else
        chunk<1>(w, xi, c, f + i, di, si, pg);
    }
  }

  void run(const float* x, int batch, float* f, float* dfdx) const {
    // A few samples would fill one vector mostly with padding: matrix-vector products, one
    // sample at a time (bench_fields: batch 1 forward + gradient, 41 us on the Eigen path before).
    if (batch <= kSingleSamples) {
      const int D = n_.spec.input_size();
      for (int i = 0; i < batch; ++i) sample(x + size_t(i) * D, f + i, dfdx ? dfdx + size_t(i) * D : nullptr);
      return;
    }
    // Each thread takes an equal share of sample vectors, so batch 64 splits 32 + 32.
    const int vectors = (batch + kLanes - 1) / kLanes;
    const int threads = std::max(1, std::min(omp_get_max_threads(), vectors));
    if (int(work_.size()) < threads) work_.resize(size_t(threads));
    if (threads == 1) {
      range(work_[0], x, 0, batch, f, dfdx);
      return;
    }
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num();
      const int v0 = vectors * t / threads, v1 = vectors * (t + 1) / threads;
      range(work_[size_t(t)], x, std::min(batch, v0 * kLanes), std::min(batch, v1 * kLanes), f, dfdx);
    }
  }

  const FieldNet& n_;
  std::unique_ptr<FieldEvaluator> eigen_;
  int widest_ = 1;
  mutable std::vector<Work> work_;  // per OpenMP thread; an evaluator is used by one caller at a time
  mutable std::vector<float> block_grads_;
  mutable One one_;
};

}  // namespace

}  // namespace nrmf::mlp

#define NRMF_CAT2(a, b) a##b
#define NRMF_CAT(a, b) NRMF_CAT2(a, b)
#define NRMF_ISA_NAMESPACE NRMF_CAT(isa_, NRMF_ISA)
namespace nrmf::mlp::NRMF_ISA_NAMESPACE {

std::unique_ptr<FieldEvaluator> make_tiled_evaluator(const FieldNet& net) { return std::make_unique<TiledEvaluator>(net); }
void dense_products(const float* W, int M, int K, const float* in, int S, int stride, float* out, bool transposed) {
  products(W, M, K, in, S, stride, out, transposed);
}

}  // namespace nrmf::mlp::NRMF_ISA_NAMESPACE
