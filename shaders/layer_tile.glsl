// What the layer shaders share (dense_*, encoder_*): the register-tiled product
// acc[i] = sum_k W[r0 + i, k] * x[k] for the 4 samples of one texel column and R = 8 rows, and
// the forward (bias, softplus, slope) and backward (slope, store or accumulate) epilogues.
// lavapipe turns SSBO loads into per-lane scalar loops (DESIGN §7) but gathers image loads of
// RGBA32F texels with vector loads, so every operand comes through imageLoad: a texel of the
// work buffer is 4 samples of one feature (feature-major, (s, k) at texel k * la + s / 4), a
// texel of the parameters 4 consecutive weights of one row. Lane i of a subgroup loads row
// r0 + i's weights and subgroupShuffle hands them to every lane: one load per 4 columns for all
// 8 rows. (subgroupBroadcast would be the natural call, but lavapipe compiles it to a loop over
// the lanes; a shuffle by a constant index becomes one vector broadcast.) All offsets are texels.
layout(set = 0, binding = 1, rgba32f) readonly uniform imageBuffer params_t;
layout(set = 0, binding = 2, rgba32f) uniform imageBuffer work_t;

const uint R = 8u;  // rows per invocation; needs subgroups of at least 8 lanes
const uint kNone = 0xffffffffu;

// Workgroups walk the row tiles first (x), so consecutive ones reuse one block of activations.
#define SAMPLE4 (gl_WorkGroupID.y * 64u + gl_LocalInvocationID.x)

// x: the input segments a (columns [0, pa)) and b (columns [pa, row_len)), each padded to 4
// columns, at texels off_a and off_b. w_first: the texel of row 0's first weight; row_len in
// floats, a multiple of 4. Rows past `rows` repeat the last (never stored).
void tile_product(out vec4 acc[R], uint r0, uint rows, uint w_first, uint row_len, uint pa, uint off_a, uint off_b,
                  uint la, uint s4) {
  uint lane = gl_SubgroupInvocationID & 7u;
  int w = int(w_first + min(r0 + lane, rows - 1u) * (row_len / 4u));
  [[unroll]] for (uint i = 0; i < R; ++i) acc[i] = vec4(0.0);
  for (uint t = 0; t < row_len / 4u; ++t) {
    vec4 c = imageLoad(params_t, w + int(t));
    uint k = 4u * t;
    int x0 = int((k < pa ? off_a + k * la : off_b + (k - pa) * la) + s4);
    [[unroll]] for (uint e = 0; e < 4u; ++e) {
      vec4 x = imageLoad(work_t, x0 + int(e * la));
      acc[0] = fma(x, vec4(subgroupShuffle(c[e], 0u)), acc[0]);
      acc[1] = fma(x, vec4(subgroupShuffle(c[e], 1u)), acc[1]);
      acc[2] = fma(x, vec4(subgroupShuffle(c[e], 2u)), acc[2]);
      acc[3] = fma(x, vec4(subgroupShuffle(c[e], 3u)), acc[3]);
      acc[4] = fma(x, vec4(subgroupShuffle(c[e], 4u)), acc[4]);
      acc[5] = fma(x, vec4(subgroupShuffle(c[e], 5u)), acc[5]);
      acc[6] = fma(x, vec4(subgroupShuffle(c[e], 6u)), acc[6]);
      acc[7] = fma(x, vec4(subgroupShuffle(c[e], 7u)), acc[7]);
    }
  }
}

// Rows [r0, r0 + R) of a forward layer: y = softplus(acc + bias) at out, its slope at slope.
// bias: float offset of the layer's biases in the parameters; lane i fetches row r0 + i's.
void store_forward(vec4 acc[R], uint r0, uint rows, uint bias, uint out_t, uint slope_t, uint la, uint s4, bool live, float beta) {
  uint bi = bias + min(r0 + (gl_SubgroupInvocationID & 7u), rows - 1u);
  float lane_bias = imageLoad(params_t, int(bi / 4u))[bi & 3u];
  float b[R];
  b[0] = subgroupShuffle(lane_bias, 0u), b[1] = subgroupShuffle(lane_bias, 1u), b[2] = subgroupShuffle(lane_bias, 2u);
  b[3] = subgroupShuffle(lane_bias, 3u), b[4] = subgroupShuffle(lane_bias, 4u), b[5] = subgroupShuffle(lane_bias, 5u);
  b[6] = subgroupShuffle(lane_bias, 6u), b[7] = subgroupShuffle(lane_bias, 7u);
  [[unroll]] for (uint i = 0; i < R; ++i) {
    uint r = r0 + i;
    if (live && r < rows) {
      vec4 act, sl;
      softplus_and_slope(acc[i] + b[i], beta, act, sl);
      imageStore(work_t, int(out_t + r * la + s4), act);
      imageStore(work_t, int(slope_t + r * la + s4), sl);
    }
  }
}

// Rows [r0, r0 + R) of an input gradient: acc times the slope of the layer below (slope_t, or
// kNone for the network's input), stored or added at out.
void store_backward(vec4 acc[R], uint r0, uint rows, uint out_t, uint slope_t, bool accum, uint la, uint s4, bool live) {
  [[unroll]] for (uint i = 0; i < R; ++i) {
    uint r = r0 + i;
    if (live && r < rows) {
      int idx = int(out_t + r * la + s4);
      vec4 v = slope_t != kNone ? acc[i] * imageLoad(work_t, int(slope_t + r * la + s4)) : acc[i];
      imageStore(work_t, idx, accum ? imageLoad(work_t, idx) + v : v);
    }
  }
}
