// Vulkan field evaluation and projection: work-buffer layout, dispatch recording, submission.
#include "kernels/vulkan/field_evaluator.hpp"

#include <cstring>

#include "kernels/error.hpp"
#include "kernels/vulkan/compute.hpp"

namespace nrmf::vk {

namespace {

using Push = std::vector<uint32_t>;
uint32_t fbits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
uint32_t groups(uint32_t n, uint32_t size = 64) { return (n + size - 1) / size; }

}  // namespace

struct VulkanFieldEvaluator::Impl {
  const mlp::FieldNet& net;
  Context& ctx;
  int kind;
  int J, I, F, H, D, L;
  std::vector<int> widths, ins;  // decoder output and input widths
  // Work-buffer offsets (floats).
  uint32_t mean, scale, zeros, ones, X, XN, HC, S2, GHC, GXN, DFDX, DONE, LAST, FINAL, ITERS, INIT;
  std::vector<uint32_t> A1, S1, GA1, DA, DS, GD;
  size_t total = 0;
  std::unique_ptr<Buffer> params, work;
  std::unique_ptr<Pipeline> dense_f, dense_b, affine, status, pose_step, motion_step;
  VkDescriptorPool dpool = VK_NULL_HANDLE;
  VkDescriptorSet set = VK_NULL_HANDLE;
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;
  VkQueryPool queries = VK_NULL_HANDLE;
  double last_seconds = -1;

  Impl(const mlp::FieldNet& n, Context& c, int k) : net(n), ctx(c), kind(k) {
    const auto& s = n.spec;
    J = s.joints, I = s.in_dim, F = s.enc_out, H = s.enc_hidden, D = s.input_size(), L = int(n.dec.size());
    const uint32_t C = kCapacity;
    auto take = [&](size_t count) {
      const uint32_t o = uint32_t(total);
      total += count;
      return o;
    };
    mean = take(D), scale = take(D), zeros = take(D), ones = take(C);
    X = take(size_t(C) * D), XN = take(size_t(C) * D);
    for (int j = 0; j < J; ++j) A1.push_back(take(size_t(C) * H)), S1.push_back(take(size_t(C) * H)), GA1.push_back(take(size_t(C) * H));
    HC = take(size_t(C) * J * F), S2 = take(size_t(C) * J * F), GHC = take(size_t(C) * J * F);
    for (int l = 0; l < L; ++l) {
      widths.push_back(n.dec[l].out);
      ins.push_back(n.dec[l].in);
      DA.push_back(take(size_t(C) * widths[l])), DS.push_back(take(size_t(C) * widths[l])), GD.push_back(take(size_t(C) * widths[l]));
    }
    GXN = take(size_t(C) * D), DFDX = take(size_t(C) * D);
    DONE = take(C), LAST = take(C), FINAL = take(C), ITERS = take(C), INIT = take(C);

    params = std::make_unique<Buffer>(ctx, n.params.size() * 4);
    work = std::make_unique<Buffer>(ctx, total * 4);
    auto make = [&](const char* name, uint32_t push) {
      const Spirv sp = shader(name);
      return std::make_unique<Pipeline>(ctx, sp.words, sp.count, 2, push, name);
    };
    dense_f = make("dense_forward", 16 * 4);
    dense_b = make("dense_backward", 16 * 4);
    affine = make("affine", 6 * 4);
    status = make("projection_status", 10 * 4);
    pose_step = make("pose_step", 8 * 4);
    motion_step = make("motion_step", 9 * 4);

    VkDescriptorPoolSize ps{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 2};
    VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    pi.maxSets = 1;
    pi.poolSizeCount = 1;
    pi.pPoolSizes = &ps;
    check(vkCreateDescriptorPool(ctx.device(), &pi, nullptr, &dpool), "vkCreateDescriptorPool");
    VkDescriptorSetLayout sl = dense_f->set_layout();
    VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    ai.descriptorPool = dpool;
    ai.descriptorSetCount = 1;
    ai.pSetLayouts = &sl;
    check(vkAllocateDescriptorSets(ctx.device(), &ai, &set), "vkAllocateDescriptorSets");
    VkDescriptorBufferInfo bi[2] = {{params->handle(), 0, VK_WHOLE_SIZE}, {work->handle(), 0, VK_WHOLE_SIZE}};
    VkWriteDescriptorSet wr[2];
    for (int i = 0; i < 2; ++i) {
      wr[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
      wr[i].dstSet = set;
      wr[i].dstBinding = uint32_t(i);
      wr[i].descriptorCount = 1;
      wr[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      wr[i].pBufferInfo = &bi[i];
    }
    vkUpdateDescriptorSets(ctx.device(), 2, wr, 0, nullptr);
    VkCommandBufferAllocateInfo ci{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    ci.commandPool = ctx.command_pool();
    ci.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ci.commandBufferCount = 1;
    check(vkAllocateCommandBuffers(ctx.device(), &ci, &cmd), "vkAllocateCommandBuffers");
    VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    check(vkCreateFence(ctx.device(), &fi, nullptr, &fence), "vkCreateFence");
    if (ctx.timestamps_supported()) {
      VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
      qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
      qi.queryCount = 2;
      check(vkCreateQueryPool(ctx.device(), &qi, nullptr, &queries), "vkCreateQueryPool");
    }
    float* wp = work->data();
    for (int i = 0; i < D; ++i) wp[zeros + i] = 0.0f;
    for (uint32_t i = 0; i < C; ++i) wp[ones + i] = 1.0f;
  }

  ~Impl() {
    VkDevice d = ctx.device();
    if (queries) vkDestroyQueryPool(d, queries, nullptr);
    if (fence) vkDestroyFence(d, fence, nullptr);
    if (cmd) vkFreeCommandBuffers(d, ctx.command_pool(), 1, &cmd);
    if (dpool) vkDestroyDescriptorPool(d, dpool, nullptr);
  }

  // Parameters and normalisation are copied at every call, so a net that changes is followed.
  void upload() {
    std::memcpy(params->data(), net.params.data(), net.params.size() * 4);
    float* wp = work->data();
    std::memcpy(wp + mean, net.input_mean.data(), size_t(D) * 4);
    std::memcpy(wp + scale, net.input_scale.data(), size_t(D) * 4);
  }

  void begin() {
    check(vkResetCommandBuffer(cmd, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo b{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    b.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    check(vkBeginCommandBuffer(cmd, &b), "vkBeginCommandBuffer");
    if (queries) {
      vkCmdResetQueryPool(cmd, queries, 0, 2);
      vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries, 0);
    }
  }

  void submit() {
    if (queries) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries, 1);
    check(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");
    VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmd;
    check(vkQueueSubmit(ctx.queue(), 1, &si, fence), "vkQueueSubmit");
    check(vkWaitForFences(ctx.device(), 1, &fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    check(vkResetFences(ctx.device(), 1, &fence), "vkResetFences");
    if (queries) {
      uint64_t t[2] = {0, 0};
      if (vkGetQueryPoolResults(ctx.device(), queries, 0, 2, sizeof t, t, 8, VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) == VK_SUCCESS)
        last_seconds = double(t[1] - t[0]) * ctx.timestamp_period_ns() * 1e-9;
    }
  }

  void dispatch(const Pipeline& p, const Push& push, uint32_t gx, uint32_t gy) {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.handle());
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout(), 0, 1, &set, 0, nullptr);
    vkCmdPushConstants(cmd, p.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, uint32_t(push.size() * 4), push.data());
    vkCmdDispatch(cmd, gx, gy, 1);
    // Every dispatch reads what the previous ones wrote.
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
  }

  void dense_forward(uint32_t n, const mlp::LayerView& v, uint32_t in_a, uint32_t off_a, uint32_t stride_a, uint32_t in_b,
                     uint32_t off_b, uint32_t stride_b, uint32_t off_out, uint32_t stride_out, uint32_t off_s, uint32_t stride_s) {
    dispatch(*dense_f, {n, in_a, in_b, uint32_t(v.out), off_a, stride_a, off_b, stride_b, uint32_t(v.w), uint32_t(v.b), off_out, stride_out, off_s,
                        stride_s, uint32_t(v.in), fbits(net.spec.beta)},
             groups(uint32_t(v.out)), n);
  }

  void dense_backward(uint32_t n, const mlp::LayerView& v, uint32_t in_a, uint32_t in_b, uint32_t off_g, uint32_t stride_g, uint32_t off_s,
                      uint32_t stride_s, uint32_t off_ga, uint32_t stride_ga, uint32_t off_gb, uint32_t stride_gb, uint32_t accum_b) {
    dispatch(*dense_b, {n, in_a, in_b, uint32_t(v.out), uint32_t(v.w), off_g, stride_g, off_s, stride_s, off_ga, stride_ga, off_gb, stride_gb, 0u,
                        accum_b, uint32_t(v.in)},
             groups(in_a + in_b), n);
  }

  void record_forward(uint32_t n) {
    const uint32_t JF = uint32_t(J * F);
    dispatch(*affine, {n, uint32_t(D), X, XN, mean, scale}, groups(uint32_t(D)), n);
    for (int j = 0; j < J; ++j) {
      const int p = net.spec.parents[j];
      dense_forward(n, net.enc1[j], uint32_t(I), XN + uint32_t(j * I), uint32_t(D), p >= 0 ? uint32_t(F) : 0u, HC + uint32_t(std::max(p, 0) * F), JF,
                    A1[j], uint32_t(H), S1[j], uint32_t(H));
      dense_forward(n, net.enc2[j], uint32_t(H), A1[j], uint32_t(H), 0, 0, 0, HC + uint32_t(j * F), JF, S2 + uint32_t(j * F), JF);
    }
    for (int l = 0; l < L; ++l) {
      const uint32_t in_off = l == 0 ? HC : DA[l - 1], in_stride = l == 0 ? JF : uint32_t(widths[l - 1]);
      dense_forward(n, net.dec[l], uint32_t(ins[l]), in_off, in_stride, 0, 0, 0, DA[l], uint32_t(widths[l]), DS[l], uint32_t(widths[l]));
    }
  }

  void record_backward(uint32_t n) {
    const uint32_t JF = uint32_t(J * F);
    for (int l = L - 1; l >= 0; --l) {
      const uint32_t g = l == L - 1 ? ones : GD[l], gs = l == L - 1 ? 1u : uint32_t(widths[l]);
      const uint32_t ga = l == 0 ? GHC : GD[l - 1], gas = l == 0 ? JF : uint32_t(widths[l - 1]);
      dense_backward(n, net.dec[l], uint32_t(ins[l]), 0, g, gs, DS[l], uint32_t(widths[l]), ga, gas, 0, 0, 0);
    }
    for (int j = J - 1; j >= 0; --j) {
      const int p = net.spec.parents[j];
      dense_backward(n, net.enc2[j], uint32_t(H), 0, GHC + uint32_t(j * F), JF, S2 + uint32_t(j * F), JF, GA1[j], uint32_t(H), 0, 0, 0);
      dense_backward(n, net.enc1[j], uint32_t(I), p >= 0 ? uint32_t(F) : 0u, GA1[j], uint32_t(H), S1[j], uint32_t(H), GXN + uint32_t(j * I),
                     uint32_t(D), GHC + uint32_t(std::max(p, 0) * F), JF, 1u);
    }
    dispatch(*affine, {n, uint32_t(D), GXN, DFDX, zeros, scale}, groups(uint32_t(D)), n);
  }

  void evaluate(const float* x, int batch, float* f, float* dfdx) {
    upload();
    float* wp = work->data();
    for (int c0 = 0; c0 < batch; c0 += kCapacity) {
      const uint32_t n = uint32_t(std::min(kCapacity, batch - c0));
      std::memcpy(wp + X, x + size_t(c0) * D, size_t(n) * D * 4);
      begin();
      record_forward(n);
      if (dfdx) record_backward(n);
      submit();
      std::memcpy(f + c0, wp + DA[L - 1], n * 4);
      if (dfdx) std::memcpy(dfdx + size_t(c0) * D, wp + DFDX, size_t(n) * D * 4);
    }
  }

  std::vector<ProjectionResult> project(float* x, int batch, const ProjectionOptions& o) {
    upload();
    float* wp = work->data();
    std::vector<ProjectionResult> res(batch);
    for (int c0 = 0; c0 < batch; c0 += kCapacity) {
      const uint32_t n = uint32_t(std::min(kCapacity, batch - c0));
      std::memcpy(wp + X, x + size_t(c0) * D, size_t(n) * D * 4);
      for (uint32_t i = 0; i < n; ++i) wp[DONE + i] = 0.0f, wp[LAST + i] = 1e30f;
      begin();
      for (int it = 0; it <= o.max_iterations; ++it) {
        record_forward(n);
        // f at the start: a copy through the affine kernel (shift 0, scale 1).
        if (it == 0) dispatch(*affine, {n, 1u, DA[L - 1], INIT, zeros, ones}, groups(1), n);
        dispatch(*status, {n, uint32_t(it), uint32_t(o.max_iterations), DA[L - 1], DONE, LAST, FINAL, ITERS, fbits(float(o.tolerance)),
                           fbits(float(o.min_decrease))},
                 groups(n), 1);
        if (it == o.max_iterations) break;
        record_backward(n);
        if (kind == 0)
          dispatch(*pose_step, {n, uint32_t(J), X, DFDX, DA[L - 1], DONE, o.rule == PoseStepRule::Nrdf ? 1u : 0u, fbits(float(o.alpha))},
                   groups(uint32_t(J)), n);
        else
          dispatch(*motion_step, {n, uint32_t(J), uint32_t(I), kind == 1 ? 4u : 7u, X, DFDX, DA[L - 1], DONE, fbits(float(o.eta))}, groups(n), 1);
      }
      submit();
      std::memcpy(x + size_t(c0) * D, wp + X, size_t(n) * D * 4);
      for (uint32_t i = 0; i < n; ++i) {
        ProjectionResult& r = res[c0 + i];
        r.f_initial = wp[INIT + i];
        r.f_final = wp[FINAL + i];
        r.iterations = int(wp[ITERS + i]);
        r.converged = r.f_final <= o.tolerance;
      }
    }
    return res;
  }
};

VulkanFieldEvaluator::VulkanFieldEvaluator(const mlp::FieldNet& net, Context& ctx, int kind) : impl_(std::make_unique<Impl>(net, ctx, kind)) {}
VulkanFieldEvaluator::~VulkanFieldEvaluator() = default;
void VulkanFieldEvaluator::forward(const float* x, int batch, float* f) { impl_->evaluate(x, batch, f, nullptr); }
void VulkanFieldEvaluator::forward_grad(const float* x, int batch, float* f, float* dfdx) { impl_->evaluate(x, batch, f, dfdx); }
void VulkanFieldEvaluator::backward_params(const float*, int, const float*, float*, float*) {
  throw Error("vulkan: training runs on the CPU backend");
}
std::vector<ProjectionResult> VulkanFieldEvaluator::project(float* x, int batch, const ProjectionOptions& o) { return impl_->project(x, batch, o); }
double VulkanFieldEvaluator::last_device_seconds() const { return impl_->last_seconds; }

std::unique_ptr<mlp::FieldEvaluator> make_vulkan_evaluator(const mlp::FieldNet& net, Context& ctx, int kind) {
  return std::make_unique<VulkanFieldEvaluator>(net, ctx, kind);
}

}  // namespace nrmf::vk
