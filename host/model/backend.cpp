// Opening the requested backend; Vulkan failures name what was found.
#include "host/model/backend.hpp"

#include <cstdio>

#include "kernels/error.hpp"
#include "kernels/vulkan/evaluator_vulkan.hpp"

namespace nrmf {

void Backend::resolve() const {
  if (!probe_.valid()) return;
  vk_ = probe_.get();  // rethrows nothing: the probe reports its own failures as notices
  if (vk_) name_ = "vulkan";
}

const std::string& Backend::name() const {
  resolve();
  return name_;
}

vk::Context* Backend::context() const {
  resolve();
  return vk_.get();
}

std::unique_ptr<mlp::FieldEvaluator> Backend::make(const mlp::FieldNet& net, FieldKind kind) const {
  if (context()) return vk::make_vulkan_evaluator(net, *vk_, kind);
  return mlp::make_fast_evaluator(net);
}

FieldFactory Backend::factory() const {
  return [this](const mlp::FieldNet& n, FieldKind k) { return make(n, k); };
}

FieldSet Backend::fields(const Model& model) const { return make_field_set(model, factory()); }

FieldSet make_field_set(const Model& model, const FieldFactory& make) {
  FieldSet s;
  s.pose = make(model.field(FieldKind::Pose), FieldKind::Pose);
  s.velocity = make(model.field(FieldKind::Velocity), FieldKind::Velocity);
  s.acceleration = make(model.field(FieldKind::Acceleration), FieldKind::Acceleration);
  if (!model.trajectory.empty()) s.trajectory = make(model.trajectory.net, FieldKind::Pose);
  s.fps = model.fps;
  return s;
}

FieldSet cpu_field_set(const Model& model) {
  return make_field_set(model, [](const mlp::FieldNet& n, FieldKind) { return mlp::make_fast_evaluator(n); });
}

std::string Backend::device() const { return context() ? vk_->device_info().name : "cpu (OpenMP)"; }

namespace {

// A GPU Vulkan context, or null (with a notice) when there is none or only a CPU implementation.
std::unique_ptr<vk::Context> probe_gpu(vk::ContextOptions vo, bool quiet) {
  try {
    vo.quiet = true;
    auto ctx = std::make_unique<vk::Context>(vo);
    // A CPU Vulkan implementation (lavapipe) is slower than the native CPU path.
    if (ctx->device_info().type != "cpu") return ctx;
    if (!quiet)
      std::fprintf(stderr, "nrmf: notice: the only Vulkan device is a CPU implementation (%s); using the CPU backend\n",
                   ctx->device_info().name.c_str());
  } catch (const std::exception& e) {
    if (!quiet) std::fprintf(stderr, "nrmf: notice: Vulkan is not usable (%s); using the CPU backend\n", e.what());
  }
  return nullptr;
}

}  // namespace

Backend open_backend(const BackendOptions& o) {
  Backend b;
  vk::ContextOptions vo;
  vo.device = o.vk_device;
  if (o.name == "vulkan") {
    b.vk_ = std::make_unique<vk::Context>(vo);
    b.name_ = "vulkan";
  } else if (o.name == "auto") {
    b.probe_ = std::async(std::launch::async, probe_gpu, vo, o.quiet);
  }
  return b;
}

}  // namespace nrmf
