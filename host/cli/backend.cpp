// Opening the requested backend; Vulkan failures name what was found.
#include "host/cli/backend.hpp"

#include <cstdio>

#include "kernels/error.hpp"
#include "kernels/vulkan/field_evaluator.hpp"

namespace nrmf::cli {

std::unique_ptr<mlp::FieldEvaluator> Backend::make(const mlp::FieldNet& net, int kind) const {
  if (vk) return vk::make_vulkan_evaluator(net, *vk, kind);
  return mlp::make_fast_evaluator(net);
}

std::string Backend::device() const { return vk ? vk->device_info().name : "cpu (OpenMP)"; }

Backend open_backend(const CommonOptions& o) {
  Backend b;
  vk::ContextOptions vo;
  vo.device = o.vk_device;
  if (o.backend == "vulkan") {
    b.vk = std::make_unique<vk::Context>(vo);
    b.name = "vulkan";
    return b;
  }
  b.name = "cpu";
  if (o.backend == "auto") {
    try {
      vo.quiet = true;
      auto ctx = std::make_unique<vk::Context>(vo);
      // A CPU Vulkan implementation (lavapipe) is slower than the native CPU path.
      if (ctx->device_info().type != "cpu") {
        b.vk = std::move(ctx);
        b.name = "vulkan";
        return b;
      }
      std::fprintf(stderr, "nrmf: notice: the only Vulkan device is a CPU implementation (%s); using the CPU backend\n",
                   ctx->device_info().name.c_str());
    } catch (const Error& e) {
      std::fprintf(stderr, "nrmf: notice: Vulkan is not usable (%s); using the CPU backend\n", e.what());
    }
  }
  return b;
}

}  // namespace nrmf::cli
