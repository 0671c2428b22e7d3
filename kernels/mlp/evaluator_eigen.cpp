// The Eigen CPU field-network evaluator (training's parameter gradients): samples in chunks of kChunk columns, every layer one
// Eigen float GEMM, OpenMP over chunks. Parameter gradients are summed chunk by chunk in a fixed
// order, so training is deterministic for a seed whatever the thread count. The Vulkan shaders
// shaders/dense_forward.comp, dense_backward.comp and affine.comp compute the same layers.
#include <omp.h>

#include <Eigen/Core>
#include <vector>

#include "kernels/mlp/evaluator.hpp"

namespace nrmf::mlp {

namespace {

using Mat = Eigen::MatrixXf;
using RowMap = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
using VecMap = Eigen::Map<const Eigen::VectorXf>;
constexpr int kChunk = 128;

struct Work {
  Mat xn, dxn;
  std::vector<Mat> u1, z1s, a1, z2s, h, dh;  // z*s hold sigmoid(beta z), the softplus slope
  Mat hcat;
  std::vector<Mat> dz_slope, dact;  // decoder: slope and activation per layer
};

class EigenEvaluator final : public FieldEvaluator {
 public:
  explicit EigenEvaluator(const FieldNet& n) : n_(n) {}
  const char* name() const override { return "cpu-eigen"; }

  void forward(const float* x, int batch, float* f) override { run(x, batch, nullptr, f, nullptr, nullptr); }
  void forward_grad(const float* x, int batch, float* f, float* dfdx) override { run(x, batch, nullptr, f, dfdx, nullptr); }
  void backward_params(const float* x, int batch, const float* dl_df, float* f, float* grad) override {
    run(x, batch, dl_df, f, nullptr, grad);
  }

 private:
  RowMap W(const LayerView& v) const { return RowMap(n_.params.data() + v.w, v.out, v.in); }
  VecMap B(const LayerView& v) const { return VecMap(n_.params.data() + v.b, v.out); }

  // a = softplus(z), s = sigmoid(beta z), written over z's storage order.
  void activate(Mat& z, Mat& slope) const {
    const float beta = n_.spec.beta;
    auto t = (z.array() * beta).eval();
    auto e = (-t.abs()).exp().eval();
    slope = (t >= 0).select(1.0f / (1.0f + e), e / (1.0f + e)).matrix();
    z = ((t.max(0.0f) + e.log1p()) / beta).matrix();
  }

  void dense(const LayerView& v, const Mat& in, Mat& act, Mat& slope) const {
    act.noalias() = W(v) * in;
    act.colwise() += B(v);
    activate(act, slope);
  }

  void chunk_forward(Work& w, const float* x, int c) const {
    const FieldNetSpec& s = n_.spec;
    const int J = s.joints, I = s.in_dim, F = s.enc_out, D = s.input_size();
    w.xn.resize(D, c);
    const Eigen::Map<const Eigen::ArrayXf> mean(n_.input_mean.data(), D), scale(n_.input_scale.data(), D);
    for (int i = 0; i < c; ++i) w.xn.col(i) = ((Eigen::Map<const Eigen::ArrayXf>(x + size_t(i) * D, D) - mean) / scale).matrix();
    w.u1.resize(J), w.z1s.resize(J), w.a1.resize(J), w.z2s.resize(J), w.h.resize(J);
    w.hcat.resize(J * F, c);
    for (int j = 0; j < J; ++j) {
      w.u1[j].resize(I + F, c);
      w.u1[j].topRows(I) = w.xn.middleRows(j * I, I);
      if (s.parents[j] >= 0)
        w.u1[j].bottomRows(F) = w.h[s.parents[j]];
      else
        w.u1[j].bottomRows(F).setZero();
      dense(n_.enc1[j], w.u1[j], w.a1[j], w.z1s[j]);
      dense(n_.enc2[j], w.a1[j], w.h[j], w.z2s[j]);
      w.hcat.middleRows(j * F, F) = w.h[j];
    }
    const size_t L = n_.dec.size();
    w.dact.resize(L), w.dz_slope.resize(L);
    for (size_t l = 0; l < L; ++l) dense(n_.dec[l], l == 0 ? w.hcat : w.dact[l - 1], w.dact[l], w.dz_slope[l]);
  }

  // g: 1 x c seeds; accumulates into gp when given, writes dxn when want_dx.
  void chunk_backward(Work& w, const Eigen::RowVectorXf& seed, float* gp, bool want_dx) const {
    const FieldNetSpec& s = n_.spec;
    const int J = s.joints, I = s.in_dim, F = s.enc_out;
    auto back = [&](const LayerView& v, const Mat& in, const Mat& slope, const Mat& g) {
      const Mat dz = g.cwiseProduct(slope);
      if (gp) {
        Eigen::Map<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(gp + v.w, v.out, v.in).noalias() +=
            dz * in.transpose();
        Eigen::Map<Eigen::VectorXf>(gp + v.b, v.out) += dz.rowwise().sum();
      }
      return Mat(W(v).transpose() * dz);
    };
    Mat g = seed;
    for (size_t l = n_.dec.size(); l-- > 0;) g = back(n_.dec[l], l == 0 ? w.hcat : w.dact[l - 1], w.dz_slope[l], g);
    w.dh.resize(J);
    for (int j = 0; j < J; ++j) w.dh[j] = g.middleRows(j * F, F);
    if (want_dx) w.dxn.resize(J * I, seed.cols());
    for (int j = J; j-- > 0;) {
      const Mat da1 = back(n_.enc2[j], w.a1[j], w.z2s[j], w.dh[j]);
      const Mat du = back(n_.enc1[j], w.u1[j], w.z1s[j], da1);
      if (want_dx) w.dxn.middleRows(j * I, I) = du.topRows(I);
      if (s.parents[j] >= 0) w.dh[s.parents[j]] += du.bottomRows(F);
    }
  }

  void run(const float* x, int batch, const float* seed, float* f, float* dfdx, float* grad) const {
    const int D = n_.spec.input_size();
    const int chunks = (batch + kChunk - 1) / kChunk;
    const size_t P = n_.param_count();
    // Aligned like the parameters (mlp::ParamVector), so the gradient sums do not depend on where
    // the allocator put them.
    std::vector<float, Eigen::aligned_allocator<float>> chunk_grads(grad ? size_t(chunks) * P : 0, 0.0f);
    const int threads = std::min(omp_get_max_threads(), std::max(1, chunks));
    if (int(work_.size()) < threads) work_.resize(size_t(threads));
    auto chunk = [&](Work& w, int ch) {
      const int i0 = ch * kChunk, c = std::min(kChunk, batch - i0);
      chunk_forward(w, x + size_t(i0) * D, c);
      for (int i = 0; i < c; ++i) f[i0 + i] = w.dact.back()(0, i);
      if (dfdx || grad) {
        Eigen::RowVectorXf s(c);
        for (int i = 0; i < c; ++i) s[i] = seed ? seed[i0 + i] : 1.0f;
        chunk_backward(w, s, grad ? chunk_grads.data() + size_t(ch) * P : nullptr, dfdx != nullptr);
        if (dfdx) {
          const Eigen::Map<const Eigen::ArrayXf> scale(n_.input_scale.data(), D);
          for (int i = 0; i < c; ++i) Eigen::Map<Eigen::ArrayXf>(dfdx + size_t(i0 + i) * D, D) = w.dxn.col(i).array() / scale;
        }
      }
    };
    // One chunk (what a clip's projection and optimisation steps mostly see) runs without an
    // OpenMP region; workspaces persist between calls so small batches allocate nothing.
    if (chunks == 1) {
      chunk(work_[0], 0);
    } else {
#pragma omp parallel num_threads(threads)
      {
        Work& w = work_[size_t(omp_get_thread_num())];
#pragma omp for schedule(static)
        for (int ch = 0; ch < chunks; ++ch) chunk(w, ch);
      }
    }
    if (grad)
      for (int ch = 0; ch < chunks; ++ch)
        Eigen::Map<Eigen::ArrayXf>(grad, Eigen::Index(P)) +=
            Eigen::Map<const Eigen::ArrayXf>(chunk_grads.data() + size_t(ch) * P, Eigen::Index(P));
  }

  const FieldNet& n_;
  mutable std::vector<Work> work_;  // per OpenMP thread; an evaluator is used by one caller at a time
};

}  // namespace

std::unique_ptr<FieldEvaluator> make_eigen_evaluator(const FieldNet& net) { return std::make_unique<EigenEvaluator>(net); }

}  // namespace nrmf::mlp
