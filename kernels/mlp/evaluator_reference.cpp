// The reference field-network evaluator: one sample at a time, obvious loops, double
// accumulation. It is the oracle the fast and Vulkan paths (shaders/*.comp) are tested against.
#include <cmath>
#include <vector>

#include "kernels/mlp/evaluator.hpp"

namespace nrmf::mlp {

namespace {

double sigmoid(double t) { return 1.0 / (1.0 + std::exp(-t)); }

class Pass {
 public:
  Pass(const FieldNet& n, const double* params) : n_(n), p_(params) {}

  struct Dense {
    std::vector<double> in, z, a;
  };

  double w(size_t k) const { return p_[k]; }

  void dense_forward(const LayerView& v, Dense& d) const {
    d.z.assign(v.out, 0.0);
    d.a.resize(v.out);
    for (int o = 0; o < v.out; ++o) {
      double s = w(v.b + o);
      for (int k = 0; k < v.in; ++k) s += w(v.w + size_t(o) * v.in + k) * d.in[k];
      d.z[o] = s;
      d.a[o] = softplus(s, double(n_.spec.beta));
    }
  }

  // da: dL/d(activation) in, returns dL/d(input); accumulates parameter gradients when asked.
  std::vector<double> dense_backward(const LayerView& v, const Dense& d, const std::vector<double>& da, double* gp) const {
    std::vector<double> dz(v.out), din(v.in, 0.0);
    for (int o = 0; o < v.out; ++o) dz[o] = da[o] * sigmoid(double(n_.spec.beta) * d.z[o]);
    for (int o = 0; o < v.out; ++o) {
      if (gp) {
        gp[v.b + o] += dz[o];
        for (int k = 0; k < v.in; ++k) gp[v.w + size_t(o) * v.in + k] += dz[o] * d.in[k];
      }
      for (int k = 0; k < v.in; ++k) din[k] += w(v.w + size_t(o) * v.in + k) * dz[o];
    }
    return din;
  }

  // Forward one sample; with seed != 0 backpropagate seed * df into gp (params) and/or gx (input).
  double run(const double* x, double seed, double* gp, double* gx) const {
    const FieldNetSpec& s = n_.spec;
    const int J = s.joints, I = s.in_dim, F = s.enc_out;
    std::vector<Dense> e1(J), e2(J), dec(n_.dec.size());
    for (int j = 0; j < J; ++j) {
      e1[j].in.assign(size_t(I + F), 0.0);
      for (int k = 0; k < I; ++k) {
        const int idx = j * I + k;
        e1[j].in[k] = (x[idx] - n_.input_mean[idx]) / n_.input_scale[idx];
      }
      if (s.parents[j] >= 0)
        for (int k = 0; k < F; ++k) e1[j].in[I + k] = e2[s.parents[j]].a[k];
      dense_forward(n_.enc1[j], e1[j]);
      e2[j].in = e1[j].a;
      dense_forward(n_.enc2[j], e2[j]);
    }
    dec[0].in.clear();
    for (int j = 0; j < J; ++j) dec[0].in.insert(dec[0].in.end(), e2[j].a.begin(), e2[j].a.end());
    for (size_t l = 0; l < n_.dec.size(); ++l) {
      if (l > 0) dec[l].in = dec[l - 1].a;
      dense_forward(n_.dec[l], dec[l]);
    }
    const double f = dec.back().a[0];
    if (seed == 0.0 || (!gp && !gx)) return f;

    std::vector<double> g = {seed};
    for (size_t l = n_.dec.size(); l-- > 0;) g = dense_backward(n_.dec[l], dec[l], g, gp);
    std::vector<std::vector<double>> dh(J, std::vector<double>(F, 0.0));
    for (int j = 0; j < J; ++j)
      for (int k = 0; k < F; ++k) dh[j][k] = g[size_t(j) * F + k];
    for (int j = J; j-- > 0;) {
      const std::vector<double> da1 = dense_backward(n_.enc2[j], e2[j], dh[j], gp);
      const std::vector<double> du = dense_backward(n_.enc1[j], e1[j], da1, gp);
      if (gx)
        for (int k = 0; k < I; ++k) gx[j * I + k] = du[k] / n_.input_scale[j * I + k];
      if (s.parents[j] >= 0)
        for (int k = 0; k < F; ++k) dh[s.parents[j]][k] += du[I + k];
    }
    return f;
  }

 private:
  const FieldNet& n_;
  const double* p_;
};

class ReferenceEvaluator final : public FieldEvaluator {
 public:
  explicit ReferenceEvaluator(const FieldNet& n) : n_(n) {}
  const char* name() const override { return "reference"; }

  void forward(const float* x, int batch, float* f) override { loop(x, batch, nullptr, f, nullptr, nullptr); }
  void forward_grad(const float* x, int batch, float* f, float* dfdx) override { loop(x, batch, nullptr, f, dfdx, nullptr); }
  void backward_params(const float* x, int batch, const float* dl_df, float* f, float* grad) override {
    loop(x, batch, dl_df, f, nullptr, grad);
  }

 private:
  void loop(const float* x, int batch, const float* seed, float* f, float* dfdx, float* grad) const {
    const std::vector<double> p(n_.params.begin(), n_.params.end());
    const Pass pass(n_, p.data());
    const int D = n_.spec.input_size();
    std::vector<double> xd(D), gx(D), gp(grad ? p.size() : 0, 0.0);
    for (int i = 0; i < batch; ++i) {
      for (int k = 0; k < D; ++k) xd[k] = x[size_t(i) * D + k];
      const double s = seed ? seed[i] : (dfdx ? 1.0 : 0.0);
      f[i] = float(pass.run(xd.data(), s, grad ? gp.data() : nullptr, dfdx ? gx.data() : nullptr));
      if (dfdx)
        for (int k = 0; k < D; ++k) dfdx[size_t(i) * D + k] = float(gx[k]);
    }
    for (size_t k = 0; k < gp.size(); ++k) grad[k] += float(gp[k]);
  }

  const FieldNet& n_;
};

}  // namespace

double reference_value(const FieldNet& net, const double* params, const double* x, double* dfdx, double* dfdp) {
  return Pass(net, params).run(x, 1.0, dfdp, dfdx);
}

std::unique_ptr<FieldEvaluator> make_reference_evaluator(const FieldNet& net) { return std::make_unique<ReferenceEvaluator>(net); }

}  // namespace nrmf::mlp
