// The one random field network of the tests and benchmarks: the model's
// architecture with seeded weights, a random input normalisation and non-zero biases (so no layer
// sits exactly at the Softplus kink), and inputs shaped like a field's.
#pragma once

#include <random>
#include <vector>

#include "kernels/mlp/field_net.hpp"
#include "kernels/priors/trajectory_field.hpp"
#include "kernels/skeleton/skeleton.hpp"
#include "kernels/so3/so3.hpp"

namespace nrmf::test {

inline mlp::FieldNet randomised(mlp::FieldNetSpec s, uint64_t seed, float beta) {
  s.beta = beta;
  mlp::FieldNet n = mlp::FieldNet::create(s, seed);
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::uniform_real_distribution<float> u(-0.2f, 0.2f), sc(0.5f, 2.0f);
  for (auto& m : n.input_mean) m = u(rng);
  for (auto& c : n.input_scale) c = sc(rng);
  for (const auto& v : n.dec)
    for (int o = 0; o < v.out; ++o) n.params[v.b + o] = u(rng) * 0.1f;
  return n;
}

inline mlp::FieldNet random_net(int in_dim, uint64_t seed, float beta = 100.0f) {
  mlp::FieldNetSpec s;
  s.parents = mlp::modelled_parents();
  s.in_dim = in_dim;
  return randomised(s, seed, beta);
}

// The trajectory field's architecture (kernels/priors/trajectory_field.hpp) over windows of
// `length` frames of the canonical body, randomised the same way.
inline mlp::FieldNet random_trajectory_net(int length, uint64_t seed, float beta = 100.0f) {
  const Skeleton& b = canonical_body();
  return randomised(trajectory_field_spec(length, std::vector<int>(b.parents.begin(), b.parents.end())), seed, beta);
}

// Per joint a unit quaternion (w >= 0) and, for velocity and acceleration inputs, small values
// as the fields see them (w / fps, a / fps^2).
inline std::vector<float> field_inputs(const mlp::FieldNet& n, int batch, uint64_t seed) {
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::normal_distribution<double> g(0, 0.5);
  const int I = n.spec.in_dim, J = n.spec.joints;
  std::vector<float> x(size_t(batch) * n.spec.input_size());
  for (int i = 0; i < batch; ++i)
    for (int j = 0; j < J; ++j) {
      float* o = &x[(size_t(i) * J + j) * I];
      const auto q = so3::canonical_hemisphere(so3::exp_quat(Eigen::Vector3d(g(rng), g(rng), g(rng))));
      o[0] = float(q.w), o[1] = float(q.x), o[2] = float(q.y), o[3] = float(q.z);
      for (int k = 4; k < I; ++k) o[k] = float(g(rng) * 0.05);
    }
  return x;
}

}  // namespace nrmf::test
