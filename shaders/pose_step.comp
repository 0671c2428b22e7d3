#version 450
// One RMF-Grad pose step for joint x of sample y: the exp-map step q <- q Exp(-alpha f b/|b|)
// along the body-frame gradient b = 1/2 vec(conj(q) g) (rule 0), or NRDF's normalised tangent
// step (rule 1). Mirrors nrmf::project_poses_cpu (kernels/projection/rmf_grad.cpp).
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;
#include "common.glsl"

// The C++ side: nrmf::vk::abi::PoseStepPush (kernels/vulkan/shader_abi.hpp), checked by ShaderAbi.PushBlocksMatchTheShaders.
layout(push_constant) uniform Push {
  uint batch, joints, off_x, off_g;
  uint off_f, off_done, rule;
  float alpha;
} pc;

vec4 qmul(vec4 a, vec4 b) {  // (w, x, y, z)
  return vec4(a.x * b.x - a.y * b.y - a.z * b.z - a.w * b.w, a.x * b.y + a.y * b.x + a.z * b.w - a.w * b.z,
              a.x * b.z - a.y * b.w + a.z * b.x + a.w * b.y, a.x * b.w + a.y * b.z - a.z * b.y + a.w * b.x);
}

void main() {
  uint j = gl_GlobalInvocationID.x, s = gl_GlobalInvocationID.y;
  if (j >= pc.joints || s >= pc.batch || w[pc.off_done + s] != 0.0) return;
  uint base = pc.off_x + (s * pc.joints + j) * 4u, gb = pc.off_g + (s * pc.joints + j) * 4u;
  vec4 q = vec4(w[base], w[base + 1u], w[base + 2u], w[base + 3u]);
  vec4 g = vec4(w[gb], w[gb + 1u], w[gb + 2u], w[gb + 3u]);
  float step = pc.alpha * w[pc.off_f + s];
  if (pc.rule == 0u) {
    vec3 b = 0.5 * qmul(vec4(q.x, -q.y, -q.z, -q.w), g).yzw;
    float nb = length(b);
    if (nb > 1e-12) {
      vec3 xi = -step * b / nb;
      float th = length(xi);
      float sh = th < 1e-4 ? 0.5 - th * th / 48.0 : sin(0.5 * th) / th;
      q = qmul(q, vec4(cos(0.5 * th), sh * xi));
    }
  } else {
    vec4 t = g - dot(g, q) * q;
    float nt = length(t);
    if (nt > 1e-12) q = q - step * t / nt;
  }
  q = normalize(q);
  if (q.x < 0.0) q = -q;
  w[base] = q.x, w[base + 1u] = q.y, w[base + 2u] = q.z, w[base + 3u] = q.w;
}
