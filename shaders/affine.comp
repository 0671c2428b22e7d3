#version 450
// out(s, k) = (in(s, k) - shift[k]) / scale[k] with arbitrary strides on both sides: the input
// normalisation (sample-major raw rows -> feature-major), the chain rule back to raw inputs
// (feature-major -> sample-major), and plain copies. Mirrors the normalisation in
// TiledEvaluator::chunk (kernels/mlp/evaluator_tiled.cpp) and EigenEvaluator::chunk_forward.
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;
#include "common.glsl"

// The C++ side: nrmf::vk::abi::AffinePush (kernels/vulkan/shader_abi.hpp), checked by ShaderAbi.PushBlocksMatchTheShaders.
layout(push_constant) uniform Push {
  uint batch, dim, off_in, in_s;
  uint in_k, off_out, out_s, out_k;
  uint off_shift, off_scale;
} pc;

void main() {
  uint s = gl_GlobalInvocationID.x, k = gl_GlobalInvocationID.y;
  if (s >= pc.batch || k >= pc.dim) return;
  w[pc.off_out + s * pc.out_s + k * pc.out_k] = (w[pc.off_in + s * pc.in_s + k * pc.in_k] - w[pc.off_shift + k]) / w[pc.off_scale + k];
}
