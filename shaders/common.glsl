// Shared declarations of the field-network shaders: the work buffer (inputs, activations,
// gradients; the layer shaders read it, and the parameters, as texels: layer_tile.glsl).
layout(std430, set = 0, binding = 0) buffer Work { float w[]; };

// softplus_beta(z) = log(1 + exp(beta z)) / beta (as nrmf::mlp::softplus) and its slope
// sigmoid(beta z), for 4 samples, sharing one exp. lavapipe does not flush subnormals, and an
// exp(-|t|) that reaches them costs microcode assists in every later product (the encoder pass
// ran 5x slower on far-off inputs), so values under 1e-20 become 0: the CPU paths flush them too.
void softplus_and_slope(vec4 z, float beta, out vec4 act, out vec4 slope) {
  vec4 t = beta * z;
  vec4 e = exp(max(-abs(t), vec4(-80.0)));
  bvec4 tiny = lessThan(e, vec4(1e-20));
  // log1p(e) without cancellation for small e.
  vec4 l = mix(log(1.0 + e), e - 0.5 * e * e, lessThan(e, vec4(1e-4)));
  act = (max(t, vec4(0.0)) + mix(l, vec4(0.0), tiny)) / beta;
  vec4 r = 1.0 / (1.0 + e);
  slope = mix(mix(e * r, vec4(0.0), tiny), r, greaterThanEqual(t, vec4(0.0)));
}
