// Field network layout and initialisation (DESIGN §6: NRDF's hierarchical encoder + decoder).
#include "kernels/mlp/field_net.hpp"

#include <cmath>
#include <random>

#include "kernels/error.hpp"
#include "kernels/skeleton/skeleton.hpp"

namespace nrmf::mlp {

bool FieldNetSpec::operator==(const FieldNetSpec& o) const {
  return joints == o.joints && parents == o.parents && in_dim == o.in_dim && enc_hidden == o.enc_hidden && enc_out == o.enc_out &&
         dec_hidden == o.dec_hidden && beta == o.beta;
}

size_t FieldNetSpec::parameter_count() const {
  size_t n = size_t(joints) * (size_t(in_dim + enc_out + 1) * enc_hidden + size_t(enc_hidden + 1) * enc_out);
  size_t in = size_t(joints) * enc_out;
  for (int h : dec_hidden) {
    n += (in + 1) * size_t(h);
    in = size_t(h);
  }
  return n + in + 1;
}

std::vector<int> modelled_parents() {
  const Skeleton& s = canonical_body();
  std::vector<int> p;
  for (int j = 1; j < s.size(); ++j) p.push_back(s.parents[j] >= 1 ? s.parents[j] - 1 : -1);
  return p;
}

float softplus(float z, float beta) {
  const float t = beta * z;
  return (std::max(t, 0.0f) + std::log1p(std::exp(-std::abs(t)))) / beta;
}
double softplus(double z, double beta) {
  const double t = beta * z;
  return (std::max(t, 0.0) + std::log1p(std::exp(-std::abs(t)))) / beta;
}

FieldNet FieldNet::create(const FieldNetSpec& spec, uint64_t seed) {
  FieldNet n;
  n.spec = spec;
  if (int(spec.parents.size()) != spec.joints) throw Error("field net: parents must list every joint");
  size_t off = 0;
  auto layer = [&](int in, int out) {
    LayerView v{in, out, off, off + size_t(in) * out};
    off = v.b + size_t(out);
    return v;
  };
  for (int j = 0; j < spec.joints; ++j) {
    n.enc1.push_back(layer(spec.in_dim + spec.enc_out, spec.enc_hidden));
    n.enc2.push_back(layer(spec.enc_hidden, spec.enc_out));
  }
  int in = spec.joints * spec.enc_out;
  for (int h : spec.dec_hidden) {
    n.dec.push_back(layer(in, h));
    in = h;
  }
  n.dec.push_back(layer(in, 1));
  n.params.assign(off, 0.0f);
  // Uniform He-style init; biases start slightly negative-free at zero.
  std::mt19937_64 rng(seed);
  auto init = [&](const LayerView& v) {
    const float a = std::sqrt(6.0f / float(v.in));
    std::uniform_real_distribution<float> u(-a, a);
    for (size_t i = 0; i < size_t(v.in) * v.out; ++i) n.params[v.w + i] = u(rng) * 0.5f;
  };
  for (int j = 0; j < spec.joints; ++j) {
    init(n.enc1[j]);
    init(n.enc2[j]);
  }
  for (const auto& v : n.dec) init(v);
  n.input_mean.assign(size_t(spec.input_size()), 0.0f);
  n.input_scale.assign(size_t(spec.input_size()), 1.0f);
  return n;
}

void FieldNet::validate(const std::string& what) const {
  const FieldNet ref = create(spec, 0);
  if (params.size() != ref.params.size())
    throw Error(what + ": " + std::to_string(params.size()) + " parameters, the architecture needs " + std::to_string(ref.params.size()));
  if (input_mean.size() != size_t(spec.input_size()) || input_scale.size() != size_t(spec.input_size()))
    throw Error(what + ": normalisation has the wrong size");
  for (float v : params)
    if (!std::isfinite(v)) throw Error(what + ": a weight is not finite");
  for (size_t i = 0; i < input_mean.size(); ++i)
    if (!std::isfinite(input_mean[i]) || !std::isfinite(input_scale[i]) || !(input_scale[i] > 0))
      throw Error(what + ": normalisation is not finite and positive");
}

}  // namespace nrmf::mlp
