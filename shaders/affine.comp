#version 450
// out[s, k] = (in[s, k] - shift[k]) / scale[k]: the input normalisation and, with a zero shift,
// the chain rule back to raw inputs. Mirrors the normalisation in Fast::chunk_forward/run.
#extension GL_GOOGLE_include_directive : require
layout(local_size_x = 64) in;
#include "common.glsl"

layout(push_constant) uniform Push { uint batch, dim, off_in, off_out, off_shift, off_scale; } pc;

void main() {
  uint k = gl_GlobalInvocationID.x, s = gl_GlobalInvocationID.y;
  if (k >= pc.dim || s >= pc.batch) return;
  w[pc.off_out + s * pc.dim + k] = (w[pc.off_in + s * pc.dim + k] - w[pc.off_shift + k]) / w[pc.off_scale + k];
}
