#version 450
// One dense layer y = softplus(W [a; b] + bias) for a batch, storing the softplus slope for the
// backward pass. Mirrors Fast::dense / Reference dense_forward (kernels/mlp/*.cpp).
// lavapipe scalarises per-lane loads (DESIGN §7), so loads are made few and wide: activations are
// feature-major (element (s, k) at off + k * ld + s) and one vec4 brings 4 samples; weight rows
// are repacked on the device with each input segment padded to 4 columns, so one vec4 brings
// 4 weights; each invocation keeps a register tile of 4 samples x 8 outputs.
// Invocation: x = group of 8 samples (two vec4s), y = tile of 8 outputs; loops run at most
// in/4 (<= 64) times.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
layout(local_size_x = 64) in;
#include "common.glsl"
layout(std430, set = 0, binding = 0) readonly buffer Params4 { vec4 p4[]; };
layout(std430, set = 0, binding = 1) buffer Work4 { vec4 w4[]; };

layout(push_constant) uniform Push {
  uint batch, pa, pb, outs;     // pa, pb: padded lengths of the a and b segments (pb = 0: no b)
  uint off_a, off_b, off_w, off_bias;
  uint off_out, off_slope, row_len, ld;
  float beta;
} pc;

void main() {
  uint s8 = gl_GlobalInvocationID.x, o0 = gl_WorkGroupID.y * 8u;
  if (s8 * 8u >= pc.batch) return;
  uint s4 = 2u * s8;
  uint rows[8];
  vec4 z[8], y[8];
  [[unroll]] for (uint i = 0; i < 8u; ++i) {
    uint o = min(o0 + i, pc.outs - 1u);  // rows past the end repeat the last; never stored
    rows[i] = (pc.off_w + o * pc.row_len) / 4u;
    z[i] = vec4(p[pc.off_bias + o]);
    y[i] = z[i];
  }
  uint la = pc.ld / 4u, a = pc.off_a / 4u + s4, b = pc.off_b / 4u + s4;
  for (uint k = 0; k < pc.pa; k += 4u) {
    uint r = a + k * la;
    vec4 x0 = w4[r], x1 = w4[r + la], x2 = w4[r + 2u * la], x3 = w4[r + 3u * la];
    vec4 u0 = w4[r + 1u], u1 = w4[r + la + 1u], u2 = w4[r + 2u * la + 1u], u3 = w4[r + 3u * la + 1u];
    [[unroll]] for (uint i = 0; i < 8u; ++i) {
      vec4 c = p4[rows[i] + k / 4u];
      z[i] += x0 * c.x + x1 * c.y + x2 * c.z + x3 * c.w;
      y[i] += u0 * c.x + u1 * c.y + u2 * c.z + u3 * c.w;
    }
  }
  uint cb = pc.pa / 4u;
  for (uint k = 0; k < pc.pb; k += 4u) {
    uint r = b + k * la;
    vec4 x0 = w4[r], x1 = w4[r + la], x2 = w4[r + 2u * la], x3 = w4[r + 3u * la];
    vec4 u0 = w4[r + 1u], u1 = w4[r + la + 1u], u2 = w4[r + 2u * la + 1u], u3 = w4[r + 3u * la + 1u];
    [[unroll]] for (uint i = 0; i < 8u; ++i) {
      vec4 c = p4[rows[i] + cb + k / 4u];
      z[i] += x0 * c.x + x1 * c.y + x2 * c.z + x3 * c.w;
      y[i] += u0 * c.x + u1 * c.y + u2 * c.z + u3 * c.w;
    }
  }
  // Fully unrolled with static indices, so the tile stays in registers.
  [[unroll]] for (uint i = 0; i < 8u; ++i) {
    uint o = o0 + i;
    if (o < pc.outs) {
      vec4 act, sl, act2, sl2;
      [[unroll]] for (uint c = 0; c < 4u; ++c) {
        act[c] = softplus_b(z[i][c], pc.beta);
        sl[c] = softplus_slope(z[i][c], pc.beta);
        act2[c] = softplus_b(y[i][c], pc.beta);
        sl2[c] = softplus_slope(y[i][c], pc.beta);
      }
      w4[pc.off_out / 4u + o * la + s4] = act;
      w4[pc.off_slope / 4u + o * la + s4] = sl;
      w4[pc.off_out / 4u + o * la + s4 + 1u] = act2;
      w4[pc.off_slope / 4u + o * la + s4 + 1u] = sl2;
    }
  }
}
