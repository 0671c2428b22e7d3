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
  std::vector<int> widths;  // decoder output widths
  // Work-buffer offsets (floats).
  uint32_t mean, scale, zeros, ones, X, XN, HC, S2, GHC, GXN, DFDX, DONE, LAST, FINAL, ITERS, INIT;
  std::vector<uint32_t> A1, S1, GA1, DA, DS, GD;
  size_t total = 0;
  // The device copy of the weights: each row's input segments padded to 4 columns so the shaders
  // read whole vec4s; biases as they are.
  struct DevLayer {
    uint32_t w = 0, b = 0, rs = 0, pa = 0, pb = 0, in_a = 0, in_b = 0;
    mlp::LayerView src;
  };
  std::vector<DevLayer> d_enc1, d_enc2, d_dec;
  size_t dev_size = 0;

  DevLayer pack(const mlp::LayerView& v, int seg_a) {
    auto ceil4 = [](uint32_t x) { return (x + 3) / 4 * 4; };
    DevLayer d;
    d.src = v;
    d.in_a = uint32_t(seg_a), d.in_b = uint32_t(v.in - seg_a);
    d.pa = ceil4(d.in_a), d.pb = ceil4(d.in_b), d.rs = d.pa + d.pb;
    d.w = uint32_t(dev_size);
    dev_size += size_t(d.rs) * v.out;
    d.b = uint32_t(dev_size);
    dev_size += (size_t(v.out) + 3) / 4 * 4;
    return d;
  }

  void repack(float* out) const {
    for (const auto* layers : {&d_enc1, &d_enc2, &d_dec})
      for (const DevLayer& d : *layers) {
        const mlp::LayerView& v = d.src;
        for (int o = 0; o < v.out; ++o) {
          float* row = out + d.w + size_t(o) * d.rs;
          const float* src = net.params.data() + v.w + size_t(o) * v.in;
          std::fill(row, row + d.rs, 0.0f);
          std::copy(src, src + d.in_a, row);
          std::copy(src + d.in_a, src + v.in, row + d.pa);
        }
        std::copy(net.params.data() + v.b, net.params.data() + v.b + v.out, out + d.b);
      }
  }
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
    // Every region starts on a 4-float boundary: the layer shaders read and write vec4s.
    auto take = [&](size_t count) {
      const uint32_t o = uint32_t(total);
      total += (count + 3) / 4 * 4;
      return o;
    };
    mean = take(D), scale = take(D), zeros = take(D), ones = take(C);
    X = take(size_t(C) * D), XN = take(size_t(C) * D);
    for (int j = 0; j < J; ++j) A1.push_back(take(size_t(C) * H)), S1.push_back(take(size_t(C) * H)), GA1.push_back(take(size_t(C) * H));
    HC = take(size_t(C) * J * F), S2 = take(size_t(C) * J * F), GHC = take(size_t(C) * J * F);
    for (int l = 0; l < L; ++l) {
      widths.push_back(n.dec[l].out);
      DA.push_back(take(size_t(C) * widths[l])), DS.push_back(take(size_t(C) * widths[l])), GD.push_back(take(size_t(C) * widths[l]));
    }
    GXN = take(size_t(C) * D), DFDX = take(size_t(C) * D);
    DONE = take(C), LAST = take(C), FINAL = take(C), ITERS = take(C), INIT = take(C);

    for (int j = 0; j < J; ++j) {
      d_enc1.push_back(pack(n.enc1[j], I));
      d_enc2.push_back(pack(n.enc2[j], H));
    }
    for (int l = 0; l < L; ++l) d_dec.push_back(pack(n.dec[l], n.dec[l].in));
    // Eight floats of slack: the backward shader's last vec4 pair may read past the final row.
    params = std::make_unique<Buffer>(ctx, (dev_size + 8) * 4);
    std::memset(params->data(), 0, (dev_size + 8) * 4);
    work = std::make_unique<Buffer>(ctx, total * 4);
    auto make = [&](const char* name, uint32_t push) {
      const Spirv sp = shader(name);
      return std::make_unique<Pipeline>(ctx, sp.words, sp.count, 2, push, name);
    };
    dense_f = make("dense_forward", 13 * 4);
    dense_b = make("dense_backward", 14 * 4);
    affine = make("affine", 10 * 4);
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
    // Zeroed once: padded vec4 reads may touch rows that are never written, and must see finite values.
    std::memset(wp, 0, total * 4);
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
    repack(params->data());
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

  // Activations are feature-major with leading dimension C: element (s, k) at off + k * C + s.
  static constexpr uint32_t C = kCapacity;

  // with_b: whether the b segment (a parent's encoding) is present for this joint.
  void dense_forward(uint32_t n, const DevLayer& d, uint32_t off_a, bool with_b, uint32_t off_b, uint32_t off_out, uint32_t off_s) {
    dispatch(*dense_f, {n, d.pa, with_b ? d.pb : 0u, uint32_t(d.src.out), off_a, off_b, d.w, d.b, off_out, off_s, d.rs, C, fbits(net.spec.beta)},
             groups((n + 7) / 8), (uint32_t(d.src.out) + 7) / 8);
  }

  void dense_backward(uint32_t n, const DevLayer& d, bool with_b, uint32_t off_g, uint32_t off_s, uint32_t off_ga, uint32_t off_gb,
                      uint32_t accum_b) {
    dispatch(*dense_b, {n, d.in_a, with_b ? d.in_b : 0u, uint32_t(d.src.out), d.w, off_g, off_s, off_ga, off_gb, 0u, accum_b, d.rs, C, d.pa},
             groups((n + 7) / 8), (d.rs + 7) / 8);
  }

  // out(s, k) = (in(s, k) - shift[k]) / scale[k] with explicit strides.
  void affine_pass(uint32_t n, uint32_t dim, uint32_t off_in, uint32_t in_s, uint32_t in_k, uint32_t off_out, uint32_t out_s, uint32_t out_k,
                   uint32_t shift, uint32_t scl) {
    dispatch(*affine, {n, dim, off_in, in_s, in_k, off_out, out_s, out_k, shift, scl}, groups(n), dim);
  }

  void record_forward(uint32_t n) {
    affine_pass(n, uint32_t(D), X, uint32_t(D), 1, XN, 1, C, mean, scale);  // raw rows -> normalised, feature-major
    for (int j = 0; j < J; ++j) {
      const int p = net.spec.parents[j];
      dense_forward(n, d_enc1[j], XN + uint32_t(j * I) * C, p >= 0, HC + uint32_t(std::max(p, 0) * F) * C, A1[j], S1[j]);
      dense_forward(n, d_enc2[j], A1[j], false, 0, HC + uint32_t(j * F) * C, S2 + uint32_t(j * F) * C);
    }
    for (int l = 0; l < L; ++l) dense_forward(n, d_dec[l], l == 0 ? HC : DA[l - 1], false, 0, DA[l], DS[l]);
  }

  void record_backward(uint32_t n) {
    for (int l = L - 1; l >= 0; --l) dense_backward(n, d_dec[l], false, l == L - 1 ? ones : GD[l], DS[l], l == 0 ? GHC : GD[l - 1], 0, 0);
    for (int j = J - 1; j >= 0; --j) {
      const int p = net.spec.parents[j];
      dense_backward(n, d_enc2[j], false, GHC + uint32_t(j * F) * C, S2 + uint32_t(j * F) * C, GA1[j], 0, 0);
      dense_backward(n, d_enc1[j], p >= 0, GA1[j], S1[j], GXN + uint32_t(j * I) * C, GHC + uint32_t(std::max(p, 0) * F) * C, 1u);
    }
    affine_pass(n, uint32_t(D), GXN, 1, C, DFDX, uint32_t(D), 1, zeros, scale);  // back to raw units, sample-major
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
      // Iterations are recorded kRound at a time; between rounds the host only checks whether
      // every sample has stopped.
      constexpr int kRound = 4;
      for (int it0 = 0; it0 <= o.max_iterations; it0 += kRound) {
        begin();
        for (int it = it0; it < it0 + kRound && it <= o.max_iterations; ++it) {
          record_forward(n);
          // f at the start: a copy through the affine kernel (shift 0, scale 1).
          if (it == 0) affine_pass(n, 1, DA[L - 1], 1, 0, INIT, 1, 0, zeros, ones);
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
        bool all_done = true;
        for (uint32_t i = 0; i < n && all_done; ++i) all_done = wp[DONE + i] != 0.0f;
        if (all_done) break;
      }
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
