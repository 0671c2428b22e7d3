#version 450
// The whole encoder's input gradient in one dispatch, joints in reverse kinematic order: from
// dz_j = g(h_j) * slope (already multiplied, see dense_backward), GA1_j = (W2_j^T dz_j) * slope1_j,
// then the joint's own inputs get W1a_j^T GA1_j and its parent's encoding gains
// (W1b_j^T GA1_j) * slope2_parent before the parent's turn. Mirrors the encoder loop of
// TiledEvaluator::chunk's backward half (kernels/mlp/evaluator_tiled.cpp). Same table, layouts and two-column alternation as
// encoder_forward.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_shuffle : require
layout(local_size_x = 64) in;
#include "common.glsl"
#include "layer_tile.glsl"

// The C++ side: nrmf::vk::abi::EncoderBackwardPush (kernels/vulkan/shader_abi.hpp), checked by ShaderAbi.PushBlocksMatchTheShaders.
layout(push_constant) uniform Push {
  uint batch, joints, table, I;
  uint F, H, cols1, cols2;        // padded row lengths of W1^T (H outputs) and W2^T (F outputs)
  uint ghc, s2, gxn, la;          // texels
} pc;

void main() {
  uint last = (pc.batch - 1u) / 4u;
  for (uint jj = pc.joints; jj > 0u; --jj) {
    uint j = jj - 1u;
    vec4 t1 = imageLoad(params_t, int(pc.table + 3u * j + 1u)), t2 = imageLoad(params_t, int(pc.table + 3u * j + 2u));
    uint ga1 = uint(t1.z), s1 = uint(t1.y), wt1 = uint(t2.x), wt2 = uint(t2.y);
    vec4 acc[R];
    for (uint h = 0; h < 2u; ++h) {
      uint col = 2u * gl_GlobalInvocationID.x + h, s4 = min(col, last);
      for (uint r0 = 0; r0 < pc.H; r0 += R) {
        tile_product(acc, r0, pc.H, wt2, pc.cols2, pc.cols2, pc.ghc + j * pc.F * pc.la, 0u, pc.la, s4);
        store_backward(acc, r0, pc.H, ga1, s1, false, pc.la, s4, col <= last);
      }
    }
    for (uint h = 0; h < 2u; ++h) {
      uint col = 2u * gl_GlobalInvocationID.x + h, s4 = min(col, last);
      for (uint r0 = 0; r0 < pc.I; r0 += R) {
        tile_product(acc, r0, pc.I, wt1, pc.cols1, pc.cols1, ga1, 0u, pc.la, s4);
        store_backward(acc, r0, pc.I, pc.gxn + j * pc.I * pc.la, kNone, false, pc.la, s4, col <= last);
      }
    }
    if (t1.w >= 0.0) {
      uint p = uint(t1.w);
      for (uint h = 0; h < 2u; ++h) {
        uint col = 2u * gl_GlobalInvocationID.x + h, s4 = min(col, last);
        for (uint r0 = 0; r0 < pc.F; r0 += R) {
          tile_product(acc, r0, pc.F, wt1 + pc.I * (pc.cols1 / 4u), pc.cols1, pc.cols1, ga1, 0u, pc.la, s4);
          store_backward(acc, r0, pc.F, pc.ghc + p * pc.F * pc.la, pc.s2 + p * pc.F * pc.la, true, pc.la, s4, col <= last);
        }
      }
    }
  }
}
