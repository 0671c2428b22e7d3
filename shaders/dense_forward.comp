#version 450
// One dense layer of the decoder, y = softplus(W x + bias), for a batch, storing the softplus
// slope for the backward pass. Mirrors dense_forward_nv
// (kernels/mlp/evaluator_tiled.cpp), EigenEvaluator::dense and the reference Pass::dense_forward.
// layer_tile.glsl's product: 4 samples x 8 outputs per invocation; the loop runs row_len / 4
// (<= 64) times. Workgroups: x = output tiles, y = blocks of 256 samples.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_shuffle : require
layout(local_size_x = 64) in;
#include "common.glsl"
#include "layer_tile.glsl"

// The C++ side: nrmf::vk::abi::DenseForwardPush (kernels/vulkan/shader_abi.hpp), checked by ShaderAbi.PushBlocksMatchTheShaders.
layout(push_constant) uniform Push {
  uint batch, outs, off_x, off_w;  // texels
  uint bias, off_out, off_slope, row_len;  // texels, except bias (floats); row_len: floats
  uint la;
  float beta;
} pc;

void main() {
  uint s4 = min(SAMPLE4, (pc.batch - 1u) / 4u), o0 = gl_WorkGroupID.x * R;
  vec4 z[R];
  tile_product(z, o0, pc.outs, pc.off_w, pc.row_len, pc.row_len, pc.off_x, 0u, pc.la, s4);
  store_forward(z, o0, pc.outs, pc.bias, pc.off_out, pc.off_slope, pc.la, s4, SAMPLE4 * 4u < pc.batch, pc.beta);
}
