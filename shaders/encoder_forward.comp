#version 450
// The whole hierarchical encoder forward in one dispatch (DESIGN §6): for every joint j in
// kinematic order, A1_j = softplus(W1_j [x_j; h_parent] + b1_j) and h_j = softplus(W2_j A1_j + b2_j),
// slopes kept for the backward pass. Mirrors the encoder loop of TiledEvaluator::chunk
// (kernels/mlp/evaluator_tiled.cpp) and the reference Pass::run. A sample's joints depend only on that sample, so each invocation walks
// the chain for its own 4 samples: one dispatch instead of two per joint, whose fixed cost was
// about half of the network's time on lavapipe. Each invocation takes two texel columns (8
// samples) and alternates them step by step: a value stored for one is read back only after a
// step of the other, which gives the stores time to land (read right after being written, they
// stalled the loads behind them and cost this pass two thirds of its time).
// Loops: joints x (tiles x texel columns), < 4 000.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_shuffle : require
layout(local_size_x = 64) in;
#include "common.glsl"
#include "layer_tile.glsl"

// The C++ side: nrmf::vk::abi::EncoderForwardPush (kernels/vulkan/shader_abi.hpp), checked by ShaderAbi.PushBlocksMatchTheShaders.
layout(push_constant) uniform Push {
  uint batch, joints, table, I;   // table: texel of the joint table (3 texels per joint)
  uint F, H, rs1, pa1;            // rs1, pa1: enc1 row length and its padded segment a (floats)
  uint rs2, xn, hc, s2;           // rs2: enc2 row length; xn, hc, s2: texels of those regions
  uint zero_rows, la;             // zero_rows: F feature rows of zeros (a root child's parent)
  float beta;
} pc;

void main() {
  uint last = (pc.batch - 1u) / 4u;
  for (uint j = 0; j < pc.joints; ++j) {
    // (w1, b1, w2, b2), (a1, s1, ga1, parent): weights in texels, biases in floats, regions in texels.
    vec4 t0 = imageLoad(params_t, int(pc.table + 3u * j)), t1 = imageLoad(params_t, int(pc.table + 3u * j + 1u));
    uint w1 = uint(t0.x), b1 = uint(t0.y), w2 = uint(t0.z), b2 = uint(t0.w), a1 = uint(t1.x), s1 = uint(t1.y);
    uint parent_h = t1.w >= 0.0 ? pc.hc + uint(t1.w) * pc.F * pc.la : pc.zero_rows;
    vec4 acc[R];
    for (uint h = 0; h < 2u; ++h) {
      uint col = 2u * gl_GlobalInvocationID.x + h, s4 = min(col, last);
      for (uint r0 = 0; r0 < pc.H; r0 += R) {
        tile_product(acc, r0, pc.H, w1, pc.rs1, pc.pa1, pc.xn + j * pc.I * pc.la, parent_h, pc.la, s4);
        store_forward(acc, r0, pc.H, b1, a1, s1, pc.la, s4, col <= last, pc.beta);
      }
    }
    for (uint h = 0; h < 2u; ++h) {
      uint col = 2u * gl_GlobalInvocationID.x + h, s4 = min(col, last);
      for (uint r0 = 0; r0 < pc.F; r0 += R) {
        tile_product(acc, r0, pc.F, w2, pc.rs2, pc.rs2, a1, 0u, pc.la, s4);
        store_forward(acc, r0, pc.F, b2, pc.hc + j * pc.F * pc.la, pc.s2 + j * pc.F * pc.la, pc.la, s4, col <= last, pc.beta);
      }
    }
  }
}
