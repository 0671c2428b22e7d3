#version 450
// Input gradient of one dense layer: g_in[k] = sum_o W[o, k] * g_out[o] * slope[o], split into the
// two input segments (a, b) and written or accumulated. Mirrors Fast::chunk_backward's `back`
// (kernels/mlp/fast.cpp) without the parameter gradients. Same layouts as dense_forward; a
// register tile of 8 samples (two vec4s) x 8 (padded) weight columns. The loop runs `outs`
// (<= 256) times.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
layout(local_size_x = 64) in;
#include "common.glsl"
layout(std430, set = 0, binding = 0) readonly buffer Params4 { vec4 p4[]; };
layout(std430, set = 0, binding = 1) buffer Work4 { vec4 w4[]; };

layout(push_constant) uniform Push {
  uint batch, in_a, in_b, outs;   // true segment lengths
  uint off_w, off_g, off_s, off_ga;
  uint off_gb, accum_a, accum_b, row_len;
  uint ld, pa;                    // pa: padded length of segment a (b starts there in a row)
} pc;

void main() {
  uint s8 = gl_GlobalInvocationID.x, k0 = gl_WorkGroupID.y * 8u;
  if (s8 * 8u >= pc.batch || k0 >= pc.row_len) return;
  uint s4 = 2u * s8;
  uint la = pc.ld / 4u;
  vec4 g[8], h[8];
  [[unroll]] for (uint i = 0; i < 8u; ++i) g[i] = vec4(0.0), h[i] = vec4(0.0);
  // row_len is a multiple of 4; the second vec4 of the last tile may read past the row (into the
  // next row or the buffer's padding): those columns are never stored.
  for (uint o = 0; o < pc.outs; ++o) {
    uint gi = pc.off_g / 4u + o * la + s4, si = pc.off_s / 4u + o * la + s4;
    vec4 dz = w4[gi] * w4[si], dy = w4[gi + 1u] * w4[si + 1u];
    uint r = (pc.off_w + o * pc.row_len + k0) / 4u;
    vec4 c0 = p4[r], c1 = p4[r + 1u];
    g[0] += dz * c0.x, g[1] += dz * c0.y, g[2] += dz * c0.z, g[3] += dz * c0.w;
    g[4] += dz * c1.x, g[5] += dz * c1.y, g[6] += dz * c1.z, g[7] += dz * c1.w;
    h[0] += dy * c0.x, h[1] += dy * c0.y, h[2] += dy * c0.z, h[3] += dy * c0.w;
    h[4] += dy * c1.x, h[5] += dy * c1.y, h[6] += dy * c1.z, h[7] += dy * c1.w;
  }
  // Fully unrolled with static indices, so the tile stays in registers.
  [[unroll]] for (uint i = 0; i < 8u; ++i) {
    uint col = k0 + i;
    if (col < pc.pa && col < pc.in_a) {
      uint idx = pc.off_ga / 4u + col * la + s4;
      w4[idx] = pc.accum_a != 0u ? w4[idx] + g[i] : g[i];
      w4[idx + 1u] = pc.accum_a != 0u ? w4[idx + 1u] + h[i] : h[i];
    } else if (col >= pc.pa && col - pc.pa < pc.in_b) {
      uint idx = pc.off_gb / 4u + (col - pc.pa) * la + s4;
      w4[idx] = pc.accum_b != 0u ? w4[idx] + g[i] : g[i];
      w4[idx + 1u] = pc.accum_b != 0u ? w4[idx + 1u] + h[i] : h[i];
    }
  }
}
