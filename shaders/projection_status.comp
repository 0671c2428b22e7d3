#version 450
// Per-sample bookkeeping of one RMF-Grad iteration: record f, count the iteration, and stop the
// sample when f <= tolerance, the iteration budget is spent, or f stopped decreasing; a sample
// whose last step raised f goes back to its row before that step. A sample that goes on saves
// its row first. Mirrors the stopping test of projection_loop (kernels/projection/rmf_grad.cpp).
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;
#include "common.glsl"

// The C++ side: nrmf::vk::abi::ProjectionStatusPush (kernels/vulkan/shader_abi.hpp), checked by ShaderAbi.PushBlocksMatchTheShaders.
layout(push_constant) uniform Push {
  uint batch, iteration, max_iterations, off_f;
  uint off_done, off_last, off_final, off_iters;
  uint off_x, off_prev, dim;
  float tolerance, min_decrease;
} pc;

void main() {
  uint s = gl_GlobalInvocationID.x;
  if (s >= pc.batch || w[pc.off_done + s] != 0.0) return;
  float f = w[pc.off_f + s];
  w[pc.off_final + s] = f;
  w[pc.off_iters + s] = float(pc.iteration);
  float last = w[pc.off_last + s];
  bool stalled = pc.iteration > 0u && last - f < pc.min_decrease;
  uint row = s * pc.dim;
  if (f <= pc.tolerance || pc.iteration >= pc.max_iterations || stalled) {
    w[pc.off_done + s] = 1.0;
    if (pc.iteration > 0u && f > last) {
      for (uint d = 0u; d < pc.dim; ++d) w[pc.off_x + row + d] = w[pc.off_prev + row + d];
      w[pc.off_final + s] = last;
      w[pc.off_iters + s] = float(pc.iteration - 1u);
    }
  } else {
    w[pc.off_last + s] = f;
    for (uint d = 0u; d < pc.dim; ++d) w[pc.off_prev + row + d] = w[pc.off_x + row + d];
  }
}
