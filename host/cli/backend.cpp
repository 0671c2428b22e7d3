// Opening the requested backend; Vulkan failures name what was found.
#include "host/cli/backend.hpp"

#include <cstdio>

#include "kernels/error.hpp"
#include "kernels/vulkan/field_evaluator.hpp"

namespace nrmf::cli {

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

std::unique_ptr<mlp::FieldEvaluator> Backend::make(const mlp::FieldNet& net, int kind) const {
  if (context()) return vk::make_vulkan_evaluator(net, *vk_, kind);
  return mlp::make_fast_evaluator(net);
}

std::string Backend::device() const { return context() ? vk_->device_info().name : "cpu (OpenMP)"; }

namespace {

// A GPU Vulkan context, or null (with a notice) when there is none or only a CPU implementation.
std::unique_ptr<vk::Context> probe_gpu(vk::ContextOptions vo) {
  try {
    vo.quiet = true;
    auto ctx = std::make_unique<vk::Context>(vo);
    // A CPU Vulkan implementation (lavapipe) is slower than the native CPU path.
    if (ctx->device_info().type != "cpu") return ctx;
    std::fprintf(stderr, "nrmf: notice: the only Vulkan device is a CPU implementation (%s); using the CPU backend\n",
                 ctx->device_info().name.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nrmf: notice: Vulkan is not usable (%s); using the CPU backend\n", e.what());
  }
  return nullptr;
}

}  // namespace

Backend open_backend(const CommonOptions& o) {
  Backend b;
  vk::ContextOptions vo;
  vo.device = o.vk_device;
  if (o.backend == "vulkan") {
    b.vk_ = std::make_unique<vk::Context>(vo);
    b.name_ = "vulkan";
  } else if (o.backend == "auto") {
    b.probe_ = std::async(std::launch::async, probe_gpu, vo);
  }
  return b;
}

}  // namespace nrmf::cli
