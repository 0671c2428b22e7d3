// Shared declarations of the field-network shaders: the parameter buffer (the CPU's flat layout,
// kernels/mlp/field_net.hpp) and the work buffer (inputs, activations, gradients).
layout(std430, set = 0, binding = 0) readonly buffer Params { float p[]; };
layout(std430, set = 0, binding = 1) buffer Work { float w[]; };

// softplus_beta(z) = log(1 + exp(beta z)) / beta, as nrmf::mlp::softplus. lavapipe does not
// flush subnormals, and an exp(-|t|) that reaches them costs microcode assists in every later
// product (the encoder pass ran 5x slower on far-off inputs), so values under 1e-20 become 0:
// the CPU paths flush them too.
float softplus_b(float z, float beta) {
  float t = beta * z;
  float e = exp(max(-abs(t), -80.0));
  // log1p(e) without cancellation for small e.
  float l = e < 1e-20 ? 0.0 : e < 1e-4 ? e - 0.5 * e * e : log(1.0 + e);
  return (max(t, 0.0) + l) / beta;
}

// d softplus / dz = sigmoid(beta z).
float softplus_slope(float z, float beta) {
  float t = beta * z;
  float e = exp(max(-abs(t), -80.0));
  return t >= 0.0 ? 1.0 / (1.0 + e) : e < 1e-20 ? 0.0 : e / (1.0 + e);
}
