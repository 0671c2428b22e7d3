// The push constants of every compute shader: one C++ struct per shader,
// member for member the GLSL `layout(push_constant) uniform Push` block of shaders/<name>.comp.
// Each struct comes from one X-macro list, which also gives the block's text for the test that
// reads the shaders (ShaderAbi.PushBlocksMatchTheShaders); sizes and offsets are static_asserts.
#pragma once

#include <cstddef>
#include <cstdint>

namespace nrmf::vk::abi {

// Ux(name): a 32-bit uint member, Fx(name): a 32-bit float; offsets are texels unless noted.
#define NRMF_PUSH_DENSE_FORWARD(Ux, Fx) \
  Ux(batch) Ux(outs) Ux(off_x) Ux(off_w) Ux(bias) Ux(off_out) Ux(off_slope) Ux(row_len) Ux(la) Fx(beta)
#define NRMF_PUSH_DENSE_BACKWARD(Ux, Fx) Ux(batch) Ux(rows) Ux(cols) Ux(off_wt) Ux(off_dz) Ux(off_out) Ux(off_slope) Ux(la)
#define NRMF_PUSH_ENCODER_FORWARD(Ux, Fx) \
  Ux(batch) Ux(joints) Ux(table) Ux(I) Ux(F) Ux(H) Ux(rs1) Ux(pa1) Ux(rs2) Ux(xn) Ux(hc) Ux(s2) Ux(zero_rows) Ux(la) Fx(beta)
#define NRMF_PUSH_ENCODER_BACKWARD(Ux, Fx) \
  Ux(batch) Ux(joints) Ux(table) Ux(I) Ux(F) Ux(H) Ux(cols1) Ux(cols2) Ux(ghc) Ux(s2) Ux(gxn) Ux(la)
#define NRMF_PUSH_AFFINE(Ux, Fx) Ux(batch) Ux(dim) Ux(off_in) Ux(in_s) Ux(in_k) Ux(off_out) Ux(out_s) Ux(out_k) Ux(off_shift) Ux(off_scale)
#define NRMF_PUSH_PROJECTION_STATUS(Ux, Fx)                                                                                         \
  Ux(batch) Ux(iteration) Ux(max_iterations) Ux(off_f) Ux(off_done) Ux(off_last) Ux(off_final) Ux(off_iters) Ux(off_x) Ux(off_prev) \
      Ux(dim) Fx(tolerance) Fx(min_decrease)
#define NRMF_PUSH_POSE_STEP(Ux, Fx) Ux(batch) Ux(joints) Ux(off_x) Ux(off_g) Ux(off_f) Ux(off_done) Ux(rule) Fx(alpha)
#define NRMF_PUSH_MOTION_STEP(Ux, Fx) Ux(batch) Ux(joints) Ux(dim) Ux(first) Ux(off_x) Ux(off_g) Ux(off_f) Ux(off_done) Fx(eta)

#define NRMF_ABI_MEMBER_U(n) uint32_t n = 0;
#define NRMF_ABI_MEMBER_F(n) float n = 0;
#define NRMF_ABI_TEXT_U(n) "uint " #n ";"
#define NRMF_ABI_TEXT_F(n) "float " #n ";"
#define NRMF_ABI_COUNT(n) +1
#define NRMF_DEFINE_PUSH(Type, shader_name, LIST)                                                        \
  struct Type {                                                                                          \
    LIST(NRMF_ABI_MEMBER_U, NRMF_ABI_MEMBER_F)                                                           \
    static constexpr const char* kShader = shader_name;                                                  \
    static constexpr const char* kBlock = LIST(NRMF_ABI_TEXT_U, NRMF_ABI_TEXT_F);                        \
    static constexpr size_t kMembers = 0 LIST(NRMF_ABI_COUNT, NRMF_ABI_COUNT);                           \
  };                                                                                                     \
  static_assert(sizeof(Type) == 4 * Type::kMembers, #Type ": push constants are packed 32-bit scalars"); \
  static_assert(sizeof(Type) <= 128, #Type ": Vulkan guarantees 128 bytes of push constants")

NRMF_DEFINE_PUSH(DenseForwardPush, "dense_forward", NRMF_PUSH_DENSE_FORWARD);
NRMF_DEFINE_PUSH(DenseBackwardPush, "dense_backward", NRMF_PUSH_DENSE_BACKWARD);
NRMF_DEFINE_PUSH(EncoderForwardPush, "encoder_forward", NRMF_PUSH_ENCODER_FORWARD);
NRMF_DEFINE_PUSH(EncoderBackwardPush, "encoder_backward", NRMF_PUSH_ENCODER_BACKWARD);
NRMF_DEFINE_PUSH(AffinePush, "affine", NRMF_PUSH_AFFINE);
NRMF_DEFINE_PUSH(ProjectionStatusPush, "projection_status", NRMF_PUSH_PROJECTION_STATUS);
NRMF_DEFINE_PUSH(PoseStepPush, "pose_step", NRMF_PUSH_POSE_STEP);
NRMF_DEFINE_PUSH(MotionStepPush, "motion_step", NRMF_PUSH_MOTION_STEP);

// The float members sit where the shaders read them (the last words of their blocks).
static_assert(offsetof(DenseForwardPush, beta) == 36);
static_assert(offsetof(EncoderForwardPush, beta) == 56);
static_assert(offsetof(ProjectionStatusPush, tolerance) == 44 && offsetof(ProjectionStatusPush, min_decrease) == 48);
static_assert(offsetof(PoseStepPush, alpha) == 28);
static_assert(offsetof(MotionStepPush, eta) == 32);

}  // namespace nrmf::vk::abi
