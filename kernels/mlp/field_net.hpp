// The field network of DESIGN §6/§8: a hierarchical per-joint encoder along the kinematic chain
// (joint j's MLP sees its own features and its parent's encoding) and an MLP decoder, Softplus(beta)
// everywhere including the output, so f >= 0. Parameters live in one flat float vector.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace nrmf::mlp {

struct FieldNetSpec {
  int joints = 21;           // modelled joints
  std::vector<int> parents;  // per modelled joint, index of its parent among them or -1
  int in_dim = 4;            // features per joint (4: q; 7: q, w/fps; 10: q, w/fps, a/fps^2)
  int enc_hidden = 16;       // hidden width of each joint's encoder MLP
  int enc_out = 8;           // encoding per joint
  std::vector<int> dec_hidden = {256, 256, 128};
  float beta = 100.0f;  // Softplus sharpness

  int input_size() const { return joints * in_dim; }
  // Weights and biases of this architecture (what FieldNet::create allocates).
  size_t parameter_count() const;
  bool operator==(const FieldNetSpec& o) const;
};

// The 21 non-root SMPL-22 joints with parents re-indexed among them (root children get -1).
std::vector<int> modelled_parents();

// 64-byte aligned storage: Eigen's kernels peel by alignment, so an aligned vector gives the same
// float sums in every run (training is deterministic for a seed) without copying the weights.
using ParamVector = std::vector<float, Eigen::aligned_allocator<float>>;

// A dense layer's place in the flat parameter vector: W is out x in, row-major, then b.
struct LayerView {
  int in = 0, out = 0;
  size_t w = 0, b = 0;
};

struct FieldNet {
  FieldNetSpec spec;
  std::vector<LayerView> enc1, enc2;  // per joint: [in_dim + enc_out] -> enc_hidden -> enc_out
  std::vector<LayerView> dec;         // joints*enc_out -> dec_hidden... -> 1
  ParamVector params;
  std::vector<float> input_mean, input_scale;  // per input element; the net sees (x - mean) / scale

  static FieldNet create(const FieldNetSpec& spec, uint64_t seed);
  size_t param_count() const { return params.size(); }
  // Throws nrmf::Error naming `what` when sizes disagree or a value is not finite.
  void validate(const std::string& what) const;
};

float softplus(float z, float beta);
double softplus(double z, double beta);

}  // namespace nrmf::mlp
