// Vulkan field evaluation and projection: the network as one command buffer of dispatches over
// the buffers of device_layout.hpp, recorded by recorder.hpp with the typed push constants of
// shader_abi.hpp, and the device-resident RMF-Grad loop.
#include "kernels/vulkan/evaluator_vulkan.hpp"

#include <algorithm>
#include <cstring>

#include "kernels/error.hpp"
#include "kernels/vulkan/compute.hpp"
#include "kernels/vulkan/device_layout.hpp"
#include "kernels/vulkan/mirror.hpp"
#include "kernels/vulkan/recorder.hpp"
#include "kernels/vulkan/shader_abi.hpp"

namespace nrmf::vk {

namespace {

uint32_t groups(uint32_t n, uint32_t size = 64) { return (n + size - 1) / size; }
// Every pipeline shares one set: the work buffer as a storage buffer (shaders/common.glsl), then
// the parameters and the work buffer as RGBA32F texel buffers (shaders/layer_tile.glsl).
const std::vector<VkDescriptorType> kBindings = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER,
                                                 VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER};
// Outputs (forward) or inputs (backward) per invocation: R in shaders/layer_tile.glsl.
constexpr uint32_t kTile = 8;

template <typename Push>
std::unique_ptr<Pipeline> make_pipeline(Context& ctx) {
  const Spirv sp = shader(Push::kShader);
  return std::make_unique<Pipeline>(ctx, sp.words, sp.count, kBindings, uint32_t(sizeof(Push)), Push::kShader);
}

void require_subgroup_shuffles(Context& ctx) {
  // The layer shaders hand weights across a subgroup by shuffles from lanes 0-7 (layer_tile.glsl).
  VkPhysicalDeviceSubgroupProperties sg{};
  sg.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES;
  VkPhysicalDeviceProperties2 props{};
  props.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  props.pNext = &sg;
  vkGetPhysicalDeviceProperties2(ctx.physical(), &props);
  if (sg.subgroupSize < 8 || !(sg.supportedOperations & VK_SUBGROUP_FEATURE_SHUFFLE_BIT) ||
      !(sg.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT))
    throw Error("vulkan: " + ctx.device_info().name + " lacks compute subgroup shuffles over at least 8 lanes (has " +
                std::to_string(sg.subgroupSize) + "); use --backend cpu");
}

}  // namespace

struct VulkanFieldEvaluator::Impl {
  const mlp::FieldNet& net;
  Context& ctx;
  FieldKind kind;
  DeviceLayout lay;
  std::unique_ptr<Mirror> params, work;
  std::unique_ptr<Pipeline> dense_f, dense_b, enc_f, enc_b, affine, status, pose_step, motion_step;
  VkDescriptorPool dpool = VK_NULL_HANDLE;
  VkDescriptorSet set = VK_NULL_HANDLE;
  std::unique_ptr<Recorder> rec;
  // What the device holds: the parameters and normalisation of the last upload.
  mlp::ParamVector held_params;
  std::vector<float> held_mean, held_scale;

  Impl(const mlp::FieldNet& n, Context& c, FieldKind k)
      : net(n),
        ctx(c),
        kind(k),
        lay((require_subgroup_shuffles(c), n), c.device_info().max_work_bytes(),
            c.staging() ? DeviceLayout::kDiscreteCapacity : DeviceLayout::kCapacity) {
    params = std::make_unique<Mirror>(ctx, lay.param_floats, lay.param_floats);
    work = std::make_unique<Mirror>(ctx, lay.work_floats, lay.staging_floats());
    dense_f = make_pipeline<abi::DenseForwardPush>(ctx);
    dense_b = make_pipeline<abi::DenseBackwardPush>(ctx);
    enc_f = make_pipeline<abi::EncoderForwardPush>(ctx);
    enc_b = make_pipeline<abi::EncoderBackwardPush>(ctx);
    affine = make_pipeline<abi::AffinePush>(ctx);
    status = make_pipeline<abi::ProjectionStatusPush>(ctx);
    pose_step = make_pipeline<abi::PoseStepPush>(ctx);
    motion_step = make_pipeline<abi::MotionStepPush>(ctx);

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
    const VkDescriptorBufferInfo bi{work->device().handle(), 0, VK_WHOLE_SIZE};
    const VkBufferView views[2] = {params->device().texel_view(), work->device().texel_view()};
    VkWriteDescriptorSet wr[3];
    for (int i = 0; i < 3; ++i) {
      wr[i] = {};
      wr[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
      wr[i].dstSet = set;
      wr[i].dstBinding = uint32_t(i);
      wr[i].descriptorCount = 1;
      wr[i].descriptorType = kBindings[i];
      if (i == 0)
        wr[i].pBufferInfo = &bi;
      else
        wr[i].pTexelBufferView = &views[i - 1];
    }
    vkUpdateDescriptorSets(ctx.device(), 3, wr, 0, nullptr);
    rec = std::make_unique<Recorder>(ctx, set);
    // Zeroed once: padded vec4 reads may touch rows that are never written, and must see finite values.
    rec->begin();
    work->zero(*rec);
    *work->put(*rec, lay.ones, 1) = 1.0f;
    submit();
  }

  ~Impl() {
    rec.reset();
    if (dpool) vkDestroyDescriptorPool(ctx.device(), dpool, nullptr);
  }

  void submit() {
    rec->submit();
    work->finish();
    params->finish();
  }

  // The parameters and normalisation go to the device when they differ from what it holds, so a
  // net that changes is followed and a fixed one costs nothing per call. Recorded into the open
  // command buffer.
  void upload() {
    if (net.params == held_params && net.input_mean == held_mean && net.input_scale == held_scale) return;
    float* p = params->put(*rec, 0, lay.param_floats);
    std::memset(p, 0, lay.param_floats * 4);
    lay.write_table(net, p);
    lay.write_weights(net, p);
    std::memcpy(work->put(*rec, lay.mean, size_t(lay.D)), net.input_mean.data(), size_t(lay.D) * 4);
    std::memcpy(work->put(*rec, lay.scale, size_t(lay.D)), net.input_scale.data(), size_t(lay.D) * 4);
    held_params = net.params, held_mean = net.input_mean, held_scale = net.input_scale;
  }

  // Activations are feature-major with leading dimension ld: element (s, k) at off + k * ld + s.
  // The decoder's dense layers; shaders take texel offsets (every region starts on a texel).
  void dense_forward(uint32_t n, const DevLayer& d, uint32_t off_a, uint32_t off_out, uint32_t off_s) {
    const abi::DenseForwardPush p{.batch = n,
                                  .outs = uint32_t(d.src.out),
                                  .off_x = off_a / 4,
                                  .off_w = d.w / 4,
                                  .bias = d.b,
                                  .off_out = off_out / 4,
                                  .off_slope = off_s / 4,
                                  .row_len = d.rs,
                                  .la = lay.ld / 4,
                                  .beta = net.spec.beta};
    rec->dispatch(*dense_f, p, (uint32_t(d.src.out) + kTile - 1) / kTile, groups((n + 3) / 4));
  }

  // The gradient with respect to a decoder layer's inputs from dz = g * slope at off_dz, times
  // the slope below at off_slope, into off_out.
  void dense_backward(uint32_t n, const DevLayer& d, uint32_t off_dz, uint32_t off_out, uint32_t off_slope) {
    const uint32_t rows = uint32_t(d.src.in);
    const abi::DenseBackwardPush p{.batch = n,
                                   .rows = rows,
                                   .cols = d.cols,
                                   .off_wt = d.wt / 4,
                                   .off_dz = off_dz / 4,
                                   .off_out = off_out / 4,
                                   .off_slope = off_slope / 4,
                                   .la = lay.ld / 4};
    rec->dispatch(*dense_b, p, (rows + kTile - 1) / kTile, groups((n + 3) / 4));
  }

  // out(s, k) = (in(s, k) - shift[k]) / scale[k] with explicit strides.
  void affine_pass(uint32_t n, uint32_t dim, uint32_t off_in, uint32_t in_s, uint32_t in_k, uint32_t off_out, uint32_t out_s,
                   uint32_t out_k, uint32_t shift, uint32_t scl) {
    const abi::AffinePush p{.batch = n,
                            .dim = dim,
                            .off_in = off_in,
                            .in_s = in_s,
                            .in_k = in_k,
                            .off_out = off_out,
                            .out_s = out_s,
                            .out_k = out_k,
                            .off_shift = shift,
                            .off_scale = scl};
    rec->dispatch(*affine, p, groups(n), dim);
  }

  void record_forward(uint32_t n) {
    const DeviceLayout& l = lay;
    affine_pass(n, uint32_t(l.D), l.X, uint32_t(l.D), 1, l.XN, 1, lay.ld, l.mean, l.scale);  // raw rows -> normalised, feature-major
    const abi::EncoderForwardPush p{.batch = n,
                                    .joints = uint32_t(l.J),
                                    .table = l.table,
                                    .I = uint32_t(l.I),
                                    .F = uint32_t(l.F),
                                    .H = uint32_t(l.H),
                                    .rs1 = l.enc1[0].rs,
                                    .pa1 = l.enc1[0].pa,
                                    .rs2 = l.enc2[0].rs,
                                    .xn = l.XN / 4,
                                    .hc = l.HC / 4,
                                    .s2 = l.S2 / 4,
                                    .zero_rows = l.zero_rows / 4,
                                    .la = lay.ld / 4,
                                    .beta = net.spec.beta};
    rec->dispatch(*enc_f, p, groups((n + 7) / 8), 1);
    for (int k = 0; k < l.L; ++k) dense_forward(n, l.dec[k], k == 0 ? l.HC : l.DA[k - 1], l.DA[k], l.DS[k]);
  }

  // Every pass leaves g * slope of the layer below, so the next one reads its dz directly; the
  // output layer's dz is its slope (df/df = 1).
  void record_backward(uint32_t n) {
    const DeviceLayout& l = lay;
    for (int k = l.L - 1; k >= 0; --k)
      dense_backward(n, l.dec[k], k == l.L - 1 ? l.DS[k] : l.GD[k], k == 0 ? l.GHC : l.GD[k - 1], k == 0 ? l.S2 : l.DS[k - 1]);
    const abi::EncoderBackwardPush p{.batch = n,
                                     .joints = uint32_t(l.J),
                                     .table = l.table,
                                     .I = uint32_t(l.I),
                                     .F = uint32_t(l.F),
                                     .H = uint32_t(l.H),
                                     .cols1 = l.enc1[0].cols,
                                     .cols2 = l.enc2[0].cols,
                                     .ghc = l.GHC / 4,
                                     .s2 = l.S2 / 4,
                                     .gxn = l.GXN / 4,
                                     .la = lay.ld / 4};
    rec->dispatch(*enc_b, p, groups((n + 7) / 8), 1);
    affine_pass(n, uint32_t(l.D), l.GXN, 1, lay.ld, l.DFDX, uint32_t(l.D), 1, l.zeros, l.scale);  // back to raw units, sample-major
  }

  void evaluate(const float* x, int batch, float* f, float* dfdx) {
    const int D = lay.D, L = lay.L;
    rec->reset_times();
    for (int c0 = 0; c0 < batch; c0 += int(lay.capacity)) {
      const uint32_t n = uint32_t(std::min(int(lay.capacity), batch - c0));
      rec->begin();
      upload();
      std::memcpy(work->put(*rec, lay.X, size_t(n) * D), x + size_t(c0) * D, size_t(n) * D * 4);
      record_forward(n);
      if (dfdx) record_backward(n);
      work->get(*rec, lay.DA[L - 1], n, f + c0);
      if (dfdx) work->get(*rec, lay.DFDX, size_t(n) * D, dfdx + size_t(c0) * D);
      submit();
    }
  }

  std::vector<ProjectionResult> project(float* x, int batch, const ProjectionOptions& o) {
    const DeviceLayout& l = lay;
    const uint32_t out = l.DA[l.L - 1];
    std::vector<ProjectionResult> res(batch);
    rec->reset_times();
    for (int c0 = 0; c0 < batch; c0 += int(lay.capacity)) {
      const uint32_t n = uint32_t(std::min(int(lay.capacity), batch - c0));
      rec->begin();
      upload();
      std::memcpy(work->put(*rec, l.X, size_t(n) * l.D), x + size_t(c0) * l.D, size_t(n) * l.D * 4);
      std::fill_n(work->put(*rec, l.DONE, n), n, 0.0f);
      std::fill_n(work->put(*rec, l.LAST, n), n, 1e30f);
      std::vector<float> done(n), init(n), final_f(n), iters(n);
      // Iterations are recorded kRound at a time; between rounds the host only checks whether
      // every sample has stopped.
      constexpr int kRound = 4;
      for (int it0 = 0; it0 <= o.max_iterations; it0 += kRound) {
        if (it0 > 0) rec->begin();
        for (int it = it0; it < it0 + kRound && it <= o.max_iterations; ++it) {
          record_forward(n);
          // f at the start: a copy through the affine kernel (shift 0, scale 1).
          if (it == 0) affine_pass(n, 1, out, 1, 0, l.INIT, 1, 0, l.zeros, l.ones);
          const abi::ProjectionStatusPush st{.batch = n,
                                             .iteration = uint32_t(it),
                                             .max_iterations = uint32_t(o.max_iterations),
                                             .off_f = out,
                                             .off_done = l.DONE,
                                             .off_last = l.LAST,
                                             .off_final = l.FINAL,
                                             .off_iters = l.ITERS,
                                             .off_x = l.X,
                                             .off_prev = l.PREV,
                                             .dim = uint32_t(l.D),
                                             .tolerance = float(o.tolerance),
                                             .min_decrease = float(o.min_decrease)};
          rec->dispatch(*status, st, groups(n), 1);
          if (it == o.max_iterations) break;
          record_backward(n);
          if (kind == FieldKind::Pose) {
            const abi::PoseStepPush p{.batch = n,
                                      .joints = uint32_t(l.J),
                                      .off_x = l.X,
                                      .off_g = l.DFDX,
                                      .off_f = out,
                                      .off_done = l.DONE,
                                      .rule = o.rule == PoseStepRule::Nrdf ? 1u : 0u,
                                      .alpha = float(o.alpha)};
            rec->dispatch(*pose_step, p, groups(uint32_t(l.J)), n);
          } else {
            const abi::MotionStepPush p{.batch = n,
                                        .joints = uint32_t(l.J),
                                        .dim = uint32_t(l.I),
                                        .first = kind == FieldKind::Velocity ? 4u : 7u,
                                        .off_x = l.X,
                                        .off_g = l.DFDX,
                                        .off_f = out,
                                        .off_done = l.DONE,
                                        .eta = float(o.eta)};
            rec->dispatch(*motion_step, p, groups(n), 1);
          }
        }
        work->get(*rec, l.DONE, n, done.data());
        submit();
        if (std::all_of(done.begin(), done.end(), [](float d) { return d != 0.0f; })) break;
      }
      rec->begin();
      work->get(*rec, l.X, size_t(n) * l.D, x + size_t(c0) * l.D);
      work->get(*rec, l.INIT, n, init.data());
      work->get(*rec, l.FINAL, n, final_f.data());
      work->get(*rec, l.ITERS, n, iters.data());
      submit();
      for (uint32_t i = 0; i < n; ++i) {
        ProjectionResult& r = res[c0 + i];
        r.f_initial = init[i];
        r.f_final = final_f[i];
        r.iterations = int(iters[i]);
        r.converged = r.f_final <= o.tolerance;
      }
    }
    return res;
  }
};

VulkanFieldEvaluator::VulkanFieldEvaluator(const mlp::FieldNet& net, Context& ctx, FieldKind kind)
    : impl_(std::make_unique<Impl>(net, ctx, kind)) {}
VulkanFieldEvaluator::~VulkanFieldEvaluator() = default;
void VulkanFieldEvaluator::forward(const float* x, int batch, float* f) { impl_->evaluate(x, batch, f, nullptr); }
void VulkanFieldEvaluator::forward_grad(const float* x, int batch, float* f, float* dfdx) { impl_->evaluate(x, batch, f, dfdx); }
void VulkanFieldEvaluator::backward_params(const float*, int, const float*, float*, float*) {
  throw Error("vulkan: training runs on the CPU backend");
}
std::vector<ProjectionResult> VulkanFieldEvaluator::project(float* x, int batch, const ProjectionOptions& o) {
  return impl_->project(x, batch, o);
}
double VulkanFieldEvaluator::device_seconds() const { return impl_->rec->device_seconds(); }
double VulkanFieldEvaluator::compute_seconds() const { return impl_->rec->compute_seconds(); }
uint32_t VulkanFieldEvaluator::capacity() const { return impl_->lay.capacity; }
bool VulkanFieldEvaluator::staged() const { return impl_->work->staged(); }

std::vector<ProjectionResult> VulkanFieldEvaluator::project_poses(Quatd* theta, int batch, const ProjectionOptions& o) {
  if (impl_->kind != FieldKind::Pose) throw Error("vulkan: project_poses needs the pose field's evaluator");
  constexpr int J = kModelledJoints;
  // The pose features are the quaternions themselves (w >= 0 representatives).
  std::vector<float> x(size_t(batch) * J * 4);
  for (int i = 0; i < batch; ++i) field_features(FieldKind::Pose, theta + size_t(i) * J, nullptr, nullptr, 1.0, &x[size_t(i) * J * 4]);
  std::vector<ProjectionResult> res = project(x.data(), batch, o);
  for (size_t i = 0; i < size_t(batch) * J; ++i) theta[i] = Quatd{x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]}.normalized();
  return res;
}

std::vector<ProjectionResult> VulkanFieldEvaluator::project_motion(FieldKind kind, const Quatd* theta, const Eigen::Vector3d* omega,
                                                                   Eigen::Vector3d* v, int batch, double fps, const ProjectionOptions& o) {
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
