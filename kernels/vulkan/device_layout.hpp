// Where everything lives on the device: the work buffer's regions (inputs,
// activations and slopes feature-major with leading dimension kLd, gradients, projection state)
// and the parameter buffer (each layer's W with its input segments padded to 4 columns for
// dense_forward, W^T with rows padded to 4 for dense_backward, biases, and the encoder's joint
// table for shaders/encoder_*.comp). Pure arithmetic on a FieldNet: tested without a device.
#pragma once

#include <cstdint>
#include <cstddef>
#include <vector>

#include "kernels/mlp/field_net.hpp"

namespace nrmf::vk {

// One dense layer's place in the parameter buffer (floats).
struct DevLayer {
  uint32_t w = 0, wt = 0, b = 0;  // W (rows of rs floats), W^T (rows of cols floats), bias
  uint32_t rs = 0, cols = 0;      // padded row lengths of W and W^T
  uint32_t pa = 0, in_a = 0;      // W's first input segment: padded width and true width
  mlp::LayerView src;             // the layer in the net's flat parameters
};

struct DeviceLayout {
  static constexpr uint32_t kCapacity = 4096;  // samples per submission on shared memory
  // ... and on a discrete GPU, whose thousands of lanes 4,096 samples leave mostly idle.
  static constexpr uint32_t kDiscreteCapacity = 16384;
  // The leading dimension is the capacity plus one cache line: a stride of exactly 16 KiB maps
  // every feature of a sample to the same cache sets, and the layer loops, walking features,
  // then miss in L1 and L2.
  static constexpr uint32_t kLd = kCapacity + 16;

  // The capacity halves from max_capacity until the work buffer fits max_work_bytes (a device's
  // limits, DeviceInfo::max_work_bytes: the trajectory field's 1,386 inputs need 232 MB at 4,096
  // samples, past lavapipe's 128 MB maxStorageBufferRange) and its offsets stay exact in a float;
  // larger batches are split into submissions of that many. Throws nrmf::Error when not even 64
  // samples fit.
  explicit DeviceLayout(const mlp::FieldNet& net, uint64_t max_work_bytes = UINT64_MAX, uint32_t max_capacity = kCapacity);

  uint32_t capacity = kCapacity, ld = kLd;  // samples per submission and the leading dimension

  int J = 0, I = 0, F = 0, H = 0, D = 0, L = 0;
  // Work-buffer regions (floats, each on a 4-float boundary: the shaders read vec4s).
  uint32_t mean = 0, scale = 0, zeros = 0, ones = 0, zero_rows = 0, X = 0, XN = 0, HC = 0, S2 = 0, GHC = 0, GXN = 0, DFDX = 0;
  uint32_t DONE = 0, LAST = 0, FINAL = 0, ITERS = 0, INIT = 0;  // projection state, one float per sample
  uint32_t PREV = 0;                                            // each sample's input row before its last step
  std::vector<uint32_t> A1, S1, GA1;                            // per joint: encoder hidden layer
  std::vector<uint32_t> DA, DS, GD;                             // per decoder layer: activation, slope, gradient
  size_t work_floats = 0;
  // The most floats one submission moves between the host and the work buffer (staging).
  size_t staging_floats() const;
  std::vector<DevLayer> enc1, enc2, dec;
  uint32_t table = 0;  // texel of the joint table (3 texels per joint)
  size_t param_floats = 0;

  // The weights and biases into the parameter buffer (out: param_floats, table included).
  void write_weights(const mlp::FieldNet& net, float* out) const;
  // The joint table: per joint (w1, b1, w2, b2), (a1, s1, ga1, parent), (wt1, wt2, 0, 0) with
  // weights and regions in texels and biases in floats, all exact in a float.
  void write_table(const mlp::FieldNet& net, float* out) const;
};

}  // namespace nrmf::vk
