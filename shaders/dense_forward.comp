#version 450
// One dense layer y = softplus(W [a; b] + bias) for a batch, storing the softplus slope for the
// backward pass. Mirrors Fast::dense / Reference dense_forward (kernels/mlp/*.cpp).
// Invocation (x: output neuron, y: sample); the loops run at most `in` (<= 256) times.
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;
#include "common.glsl"

layout(push_constant) uniform Push {
  uint batch, in_a, in_b, outs;
  uint off_a, stride_a, off_b, stride_b;
  uint off_w, off_bias, off_out, stride_out;
  uint off_slope, stride_slope, row_len;
  float beta;
} pc;

void main() {
  uint o = gl_GlobalInvocationID.x, s = gl_GlobalInvocationID.y;
  if (o >= pc.outs || s >= pc.batch) return;
  // row_len is the layer's full input width: a joint without a parent still has those columns.
  uint row = pc.off_w + o * pc.row_len;
  float z = p[pc.off_bias + o];
  uint a = pc.off_a + s * pc.stride_a;
  for (uint k = 0; k < pc.in_a; ++k) z += p[row + k] * w[a + k];
  uint b = pc.off_b + s * pc.stride_b;
  for (uint k = 0; k < pc.in_b; ++k) z += p[row + pc.in_a + k] * w[b + k];
  w[pc.off_out + s * pc.stride_out + o] = softplus_b(z, pc.beta);
  w[pc.off_slope + s * pc.stride_slope + o] = softplus_slope(z, pc.beta);
}
