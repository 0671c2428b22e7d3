#version 450
// One RMF-Grad Newton step for a velocity (kind 1) or acceleration (kind 2) sample x: in feature
// units v <- v - eta f g / |g|^2 over the sample's moving components, the conditioning fixed.
// Mirrors nrmf::project_motion_cpu (kernels/projection/rmf_grad.cpp); loops: 21 joints x 3.
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;
#include "common.glsl"

// The C++ side: nrmf::vk::abi::MotionStepPush (kernels/vulkan/shader_abi.hpp), checked by ShaderAbi.PushBlocksMatchTheShaders.
layout(push_constant) uniform Push {
  uint batch, joints, dim, first;
  uint off_x, off_g, off_f, off_done;
  float eta;
} pc;

void main() {
  uint s = gl_GlobalInvocationID.x;
  if (s >= pc.batch || w[pc.off_done + s] != 0.0) return;
  float n2 = 0.0;
  for (uint j = 0; j < pc.joints; ++j)
    for (uint a = 0; a < 3u; ++a) {
      float g = w[pc.off_g + s * pc.joints * pc.dim + j * pc.dim + pc.first + a];
      n2 += g * g;
    }
  if (n2 < 1e-30) return;
  float k = pc.eta * w[pc.off_f + s] / n2;
  for (uint j = 0; j < pc.joints; ++j)
    for (uint a = 0; a < 3u; ++a) {
      uint i = s * pc.joints * pc.dim + j * pc.dim + pc.first + a;
      w[pc.off_x + i] -= k * w[pc.off_g + i];
    }
}
