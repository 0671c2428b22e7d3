#version 450
// Input gradient of one dense layer: g_in[k] = sum_o W[o, k] * g_out[o] * slope[o], split into the
// two input segments (a, b) and written or accumulated. Mirrors Fast::chunk_backward's `back`
// (kernels/mlp/fast.cpp) without the parameter gradients. Invocation (x: input k, y: sample).
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;
#include "common.glsl"

layout(push_constant) uniform Push {
  uint batch, in_a, in_b, outs;
  uint off_w, off_g, stride_g, off_s;
  uint stride_s, off_ga, stride_ga, off_gb;
  uint stride_gb, accum_a, accum_b, row_len;
} pc;

void main() {
  uint k = gl_GlobalInvocationID.x, s = gl_GlobalInvocationID.y;
  uint n = pc.in_a + pc.in_b;
  if (k >= n || s >= pc.batch) return;
  float g = 0.0;
  uint go = pc.off_g + s * pc.stride_g, so = pc.off_s + s * pc.stride_s;
  for (uint o = 0; o < pc.outs; ++o) g += p[pc.off_w + o * pc.row_len + k] * w[go + o] * w[so + o];
  if (k < pc.in_a) {
    uint i = pc.off_ga + s * pc.stride_ga + k;
    w[i] = pc.accum_a != 0u ? w[i] + g : g;
  } else {
    uint i = pc.off_gb + s * pc.stride_gb + (k - pc.in_a);
    w[i] = pc.accum_b != 0u ? w[i] + g : g;
  }
}
