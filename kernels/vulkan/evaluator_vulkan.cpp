// Vulkan field evaluation and projection: work-buffer layout, dispatch recording, submission.
#include "kernels/vulkan/evaluator_vulkan.hpp"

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
// Every pipeline shares one set: the work buffer as a storage buffer (shaders/common.glsl), then
// the parameters and the work buffer as RGBA32F texel buffers (shaders/layer_tile.glsl).
const std::vector<VkDescriptorType> kBindings = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER,
                                                 VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER};
// Outputs (forward) or inputs (backward) per invocation: R in shaders/layer_tile.glsl.
constexpr uint32_t kTile = 8;

}  // namespace

struct VulkanFieldEvaluator::Impl {
  const mlp::FieldNet& net;
  Context& ctx;
  FieldKind kind;
  int J, I, F, H, D, L;
  std::vector<int> widths;  // decoder output widths
  // Work-buffer offsets (floats).
  uint32_t mean, scale, zeros, ones, zero_rows, X, XN, HC, S2, GHC, GXN, DFDX, DONE, LAST, FINAL, ITERS, INIT;
  std::vector<uint32_t> A1, S1, GA1, DA, DS, GD;
  size_t total = 0;
  // The device copy of the weights, twice: W with each row's input segments padded to 4 columns
  // (dense_forward) and W^T with rows padded to 4 (dense_backward); biases as they are.
  struct DevLayer {
    uint32_t w = 0, wt = 0, b = 0, rs = 0, cols = 0, pa = 0, in_a = 0;
    mlp::LayerView src;
  };
  std::vector<DevLayer> d_enc1, d_enc2, d_dec;
  size_t dev_size = 0;
  uint32_t table = 0;  // texel of the encoder joint table

  DevLayer pack(const mlp::LayerView& v, int seg_a) {
    auto ceil = [](uint32_t x, uint32_t m) { return (x + m - 1) / m * m; };
    DevLayer d;
    d.src = v;
    d.in_a = uint32_t(seg_a);
    d.pa = ceil(d.in_a, 4), d.rs = d.pa + ceil(uint32_t(v.in - seg_a), 4), d.cols = ceil(uint32_t(v.out), 4);
    d.w = uint32_t(dev_size);
    dev_size += size_t(d.rs) * v.out;
    d.wt = uint32_t(dev_size);
    dev_size += size_t(d.cols) * v.in;
    d.b = uint32_t(dev_size);
    dev_size += ceil(uint32_t(v.out), 4);
    return d;
  }

  void repack(float* out) const {
    for (const auto* layers : {&d_enc1, &d_enc2, &d_dec})
      for (const DevLayer& d : *layers) {
        const mlp::LayerView& v = d.src;
        std::fill(out + d.w, out + d.b, 0.0f);
        for (int o = 0; o < v.out; ++o) {
          float* row = out + d.w + size_t(o) * d.rs;
          const float* src = net.params.data() + v.w + size_t(o) * v.in;
          std::copy(src, src + d.in_a, row);
          std::copy(src + d.in_a, src + v.in, row + d.pa);
          for (int k = 0; k < v.in; ++k) out[d.wt + size_t(k) * d.cols + o] = src[k];
        }
        std::copy(net.params.data() + v.b, net.params.data() + v.b + v.out, out + d.b);
      }
  }
  std::unique_ptr<Buffer> params, work;
  std::unique_ptr<Pipeline> dense_f, dense_b, enc_f, enc_b, affine, status, pose_step, motion_step;
  VkDescriptorPool dpool = VK_NULL_HANDLE;
  VkDescriptorSet set = VK_NULL_HANDLE;
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;
  VkQueryPool queries = VK_NULL_HANDLE;
  double last_seconds = -1;

  Impl(const mlp::FieldNet& n, Context& c, FieldKind k) : net(n), ctx(c), kind(k) {
    const auto& s = n.spec;
    // The layer shaders hand weights across a subgroup by shuffles from lanes 0-7 (layer_tile.glsl).
    VkPhysicalDeviceSubgroupProperties sg{};
    sg.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES;
    VkPhysicalDeviceProperties2 props{};
    props.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
    props.pNext = &sg;
    vkGetPhysicalDeviceProperties2(ctx.physical(), &props);
    if (sg.subgroupSize < 8 || !(sg.supportedOperations & VK_SUBGROUP_FEATURE_SHUFFLE_BIT) || !(sg.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT))
      throw Error("vulkan: " + ctx.device_info().name + " lacks compute subgroup shuffles over at least 8 lanes (has " + std::to_string(sg.subgroupSize) +
                  "); use --backend cpu");
    J = s.joints, I = s.in_dim, F = s.enc_out, H = s.enc_hidden, D = s.input_size(), L = int(n.dec.size());
    // Every region starts on a 4-float boundary: the layer shaders read and write vec4s.
    auto take = [&](size_t count) {
      const uint32_t o = uint32_t(total);
      total += (count + 3) / 4 * 4;
      return o;
    };
    mean = take(D), scale = take(D), zeros = take(D), ones = take(1), zero_rows = take(size_t(C) * F);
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
    // The encoder shaders' joint table, 3 texels per joint (shaders/encoder_forward.comp):
    // (w1, b1, w2, b2), (a1, s1, ga1, parent), (wt1, wt2, 0, 0); weights and regions in texels,
    // biases in floats, all exact in a float.
    table = uint32_t(dev_size / 4);
    dev_size += size_t(12) * J;
    if (dev_size >= (size_t(1) << 24) || total / 4 >= (size_t(1) << 24)) throw Error("vulkan: network too large for the device layout");
    params = std::make_unique<Buffer>(ctx, dev_size * 4);
    std::memset(params->data(), 0, dev_size * 4);
    for (int j = 0; j < J; ++j) {
      const DevLayer &e1 = d_enc1[j], &e2 = d_enc2[j];
      const float row[12] = {float(e1.w / 4), float(e1.b),      float(e2.w / 4),           float(e2.b),  float(A1[j] / 4), float(S1[j] / 4),
                             float(GA1[j] / 4), float(n.spec.parents[j]), float(e1.wt / 4), float(e2.wt / 4), 0.0f, 0.0f};
      std::copy(row, row + 12, params->data() + size_t(table) * 4 + size_t(j) * 12);
    }
    work = std::make_unique<Buffer>(ctx, total * 4);
    auto make = [&](const char* name, uint32_t push) {
      const Spirv sp = shader(name);
      return std::make_unique<Pipeline>(ctx, sp.words, sp.count, kBindings, push, name);
    };
    dense_f = make("dense_forward", 10 * 4);
    dense_b = make("dense_backward", 8 * 4);
    enc_f = make("encoder_forward", 15 * 4);
    enc_b = make("encoder_backward", 12 * 4);
    affine = make("affine", 10 * 4);
    status = make("projection_status", 10 * 4);
    pose_step = make("pose_step", 8 * 4);
    motion_step = make("motion_step", 9 * 4);

    VkDescriptorPoolSize ps[2] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1}, {VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER, 2}};
    VkDescriptorPoolCreateInfo pi{};
    pi.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
    pi.maxSets = 1;
    pi.poolSizeCount = 2;
    pi.pPoolSizes = ps;
    check(vkCreateDescriptorPool(ctx.device(), &pi, nullptr, &dpool), "vkCreateDescriptorPool");
    VkDescriptorSetLayout sl = dense_f->set_layout();
    VkDescriptorSetAllocateInfo ai{};
    ai.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    ai.descriptorPool = dpool;
    ai.descriptorSetCount = 1;
    ai.pSetLayouts = &sl;
    check(vkAllocateDescriptorSets(ctx.device(), &ai, &set), "vkAllocateDescriptorSets");
    const VkDescriptorBufferInfo bi{work->handle(), 0, VK_WHOLE_SIZE};
    const VkBufferView views[2] = {params->texel_view(), work->texel_view()};
    VkWriteDescriptorSet wr[3];
    for (int i = 0; i < 3; ++i) {
      wr[i] = {};
      wr[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
      wr[i].dstSet = set;
      wr[i].dstBinding = uint32_t(i);
      wr[i].descriptorCount = 1;
      wr[i].descriptorType = kBindings[i];
      if (i == 0) wr[i].pBufferInfo = &bi;
      else wr[i].pTexelBufferView = &views[i - 1];
    }
    vkUpdateDescriptorSets(ctx.device(), 3, wr, 0, nullptr);
    VkCommandBufferAllocateInfo ci{};
    ci.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
    ci.commandPool = ctx.command_pool();
    ci.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ci.commandBufferCount = 1;
    check(vkAllocateCommandBuffers(ctx.device(), &ci, &cmd), "vkAllocateCommandBuffers");
    VkFenceCreateInfo fi{};
    fi.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
    check(vkCreateFence(ctx.device(), &fi, nullptr, &fence), "vkCreateFence");
    if (ctx.timestamps_supported()) {
      VkQueryPoolCreateInfo qi{};
      qi.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
      qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
      qi.queryCount = 2;
      check(vkCreateQueryPool(ctx.device(), &qi, nullptr, &queries), "vkCreateQueryPool");
    }
    float* wp = work->data();
    // Zeroed once: padded vec4 reads may touch rows that are never written, and must see finite values.
    std::memset(wp, 0, total * 4);
    wp[ones] = 1.0f;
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
    VkCommandBufferBeginInfo b{};
    b.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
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
    VkSubmitInfo si{};
    si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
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
    VkMemoryBarrier mb{};
    mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
  }

  // Activations are feature-major with leading dimension C: element (s, k) at off + k * C + s.
  // C is the capacity plus one cache line: a stride of exactly 16 KiB maps every feature of a
  // sample to the same cache sets, and the layer loops, walking k, then miss in L1 and L2.
  static constexpr uint32_t C = kCapacity + 16;

  // The decoder's dense layers; shaders take texel offsets (every region starts on a texel).
  void dense_forward(uint32_t n, const DevLayer& d, uint32_t off_a, uint32_t off_out, uint32_t off_s) {
    dispatch(*dense_f, {n, uint32_t(d.src.out), off_a / 4, d.w / 4, d.b, off_out / 4, off_s / 4, d.rs, C / 4, fbits(net.spec.beta)},
             (uint32_t(d.src.out) + kTile - 1) / kTile, groups((n + 3) / 4));
  }

  // The gradient with respect to a decoder layer's inputs from dz = g * slope at off_dz, times
  // the slope below at off_slope, into off_out.
  void dense_backward(uint32_t n, const DevLayer& d, uint32_t off_dz, uint32_t off_out, uint32_t off_slope) {
    const uint32_t rows = uint32_t(d.src.in);
    dispatch(*dense_b, {n, rows, d.cols, d.wt / 4, off_dz / 4, off_out / 4, off_slope / 4, C / 4}, (rows + kTile - 1) / kTile,
             groups((n + 3) / 4));
  }

  // out(s, k) = (in(s, k) - shift[k]) / scale[k] with explicit strides.
  void affine_pass(uint32_t n, uint32_t dim, uint32_t off_in, uint32_t in_s, uint32_t in_k, uint32_t off_out, uint32_t out_s, uint32_t out_k,
                   uint32_t shift, uint32_t scl) {
    dispatch(*affine, {n, dim, off_in, in_s, in_k, off_out, out_s, out_k, shift, scl}, groups(n), dim);
  }

  void record_forward(uint32_t n) {
    affine_pass(n, uint32_t(D), X, uint32_t(D), 1, XN, 1, C, mean, scale);  // raw rows -> normalised, feature-major
    const DevLayer &e1 = d_enc1[0], &e2 = d_enc2[0];
    dispatch(*enc_f, {n, uint32_t(J), table, uint32_t(I), uint32_t(F), uint32_t(H), e1.rs, e1.pa, e2.rs, XN / 4, HC / 4, S2 / 4, zero_rows / 4, C / 4,
                      fbits(net.spec.beta)},
             groups((n + 7) / 8), 1);
    for (int l = 0; l < L; ++l) dense_forward(n, d_dec[l], l == 0 ? HC : DA[l - 1], DA[l], DS[l]);
  }

  // Every pass leaves g * slope of the layer below, so the next one reads its dz directly; the
  // output layer's dz is its slope (df/df = 1).
  void record_backward(uint32_t n) {
    for (int l = L - 1; l >= 0; --l) dense_backward(n, d_dec[l], l == L - 1 ? DS[l] : GD[l], l == 0 ? GHC : GD[l - 1], l == 0 ? S2 : DS[l - 1]);
    dispatch(*enc_b, {n, uint32_t(J), table, uint32_t(I), uint32_t(F), uint32_t(H), d_enc1[0].cols, d_enc2[0].cols, GHC / 4, S2 / 4, GXN / 4, C / 4},
             groups((n + 7) / 8), 1);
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
          if (kind == FieldKind::Pose)
            dispatch(*pose_step, {n, uint32_t(J), X, DFDX, DA[L - 1], DONE, o.rule == PoseStepRule::Nrdf ? 1u : 0u, fbits(float(o.alpha))},
                     groups(uint32_t(J)), n);
          else
            dispatch(*motion_step, {n, uint32_t(J), uint32_t(I), kind == FieldKind::Velocity ? 4u : 7u, X, DFDX, DA[L - 1], DONE, fbits(float(o.eta))}, groups(n), 1);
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

VulkanFieldEvaluator::VulkanFieldEvaluator(const mlp::FieldNet& net, Context& ctx, FieldKind kind) : impl_(std::make_unique<Impl>(net, ctx, kind)) {}
VulkanFieldEvaluator::~VulkanFieldEvaluator() = default;
void VulkanFieldEvaluator::forward(const float* x, int batch, float* f) { impl_->evaluate(x, batch, f, nullptr); }
void VulkanFieldEvaluator::forward_grad(const float* x, int batch, float* f, float* dfdx) { impl_->evaluate(x, batch, f, dfdx); }
void VulkanFieldEvaluator::backward_params(const float*, int, const float*, float*, float*) {
  throw Error("vulkan: training runs on the CPU backend");
}
std::vector<ProjectionResult> VulkanFieldEvaluator::project(float* x, int batch, const ProjectionOptions& o) { return impl_->project(x, batch, o); }
double VulkanFieldEvaluator::last_device_seconds() const { return impl_->last_seconds; }

std::vector<ProjectionResult> VulkanFieldEvaluator::project_poses(Quatd* theta, int batch, const ProjectionOptions& o) {
  if (impl_->kind != FieldKind::Pose) throw Error("vulkan: project_poses needs the pose field's evaluator");
  constexpr int J = kModelledJoints;
  // The pose features are the quaternions themselves (w >= 0 representatives).
  std::vector<float> x(size_t(batch) * J * 4);
  for (size_t i = 0; i < size_t(batch) * J; ++i) {
    const Quatd q = so3::canonical_hemisphere(theta[i]);
    x[4 * i] = float(q.w), x[4 * i + 1] = float(q.x), x[4 * i + 2] = float(q.y), x[4 * i + 3] = float(q.z);
  }
  std::vector<ProjectionResult> res = project(x.data(), batch, o);
  for (size_t i = 0; i < size_t(batch) * J; ++i) theta[i] = Quatd{x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]}.normalized();
  return res;
}

std::vector<ProjectionResult> VulkanFieldEvaluator::project_motion(FieldKind kind, const Quatd* theta, const Eigen::Vector3d* omega, Eigen::Vector3d* v,
                                                                   int batch, double fps, const ProjectionOptions& o) {
  if (kind == FieldKind::Pose || kind != impl_->kind) throw Error("vulkan: project_motion needs the evaluator of the field it projects");
  constexpr int J = kModelledJoints;
  const bool velocity = kind == FieldKind::Velocity;
  const int D = field_in_dim(kind) * J, at = velocity ? 4 : 7;
  // The device moves the features (v / fps or v / fps^2); the rows go back to v's own units.
  const double unit = velocity ? fps : fps * fps;
  std::vector<float> x(size_t(batch) * D);
  for (int i = 0; i < batch; ++i) {
    const size_t r = size_t(i) * J;
    field_features(kind, theta + r, velocity ? v + r : omega + r, velocity ? nullptr : v + r, fps, &x[size_t(i) * D]);
  }
  std::vector<ProjectionResult> res = project(x.data(), batch, o);
  for (int i = 0; i < batch; ++i)
    for (int j = 0; j < J; ++j) {
      const float* xj = &x[size_t(i) * D + size_t(j) * field_in_dim(kind) + at];
      v[size_t(i) * J + j] = Eigen::Vector3d(xj[0], xj[1], xj[2]) * unit;
    }
  return res;
}

std::unique_ptr<mlp::FieldEvaluator> make_vulkan_evaluator(const mlp::FieldNet& net, Context& ctx, FieldKind kind) {
  return std::make_unique<VulkanFieldEvaluator>(net, ctx, kind);
}

}  // namespace nrmf::vk
