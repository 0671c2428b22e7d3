#version 450
// Input gradient of one dense layer of the decoder from its transposed weights W^T:
// g_in[k] = (sum_o W[o, k] * dz[o]) * slope_below[k]. dz = g_out * slope
// arrives already multiplied (every backward pass applies the slope of the layer below, so a
// slope is read once per output, not once per product). Mirrors dense_backward_nv
// (kernels/mlp/evaluator_tiled.cpp) and EigenEvaluator::chunk_backward without the parameter gradients. layer_tile.glsl's product over W^T
// (row k holds W[., k], padded to 4 columns); the loop runs cols / 4 (<= 64) times.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_shuffle : require
layout(local_size_x = 64) in;
#include "common.glsl"
#include "layer_tile.glsl"

// The C++ side: nrmf::vk::abi::DenseBackwardPush (kernels/vulkan/shader_abi.hpp), checked by ShaderAbi.PushBlocksMatchTheShaders.
layout(push_constant) uniform Push {
  uint batch, rows, cols, off_wt;  // rows: the layer's inputs; cols: padded row length of W^T (floats)
  uint off_dz, off_out, off_slope, la;  // texels; off_slope: the slope of the layer below
} pc;

void main() {
  uint s4 = min(SAMPLE4, (pc.batch - 1u) / 4u), r0 = gl_WorkGroupID.x * R;
  vec4 g[R];
  tile_product(g, r0, pc.rows, pc.off_wt, pc.cols, pc.cols, pc.off_dz, 0u, pc.la, s4);
  store_backward(g, r0, pc.rows, pc.off_out, pc.off_slope, false, pc.la, s4, SAMPLE4 * 4u < pc.batch);
}
