// Command recording and submission for one evaluator: a primary command
// buffer with a fence and, where the queue has them, two timestamp queries around the work;
// every dispatch binds one descriptor set, pushes its shader's typed constants
// (kernels/vulkan/shader_abi.hpp) and is followed by a compute-to-compute barrier.
#pragma once

#include "kernels/vulkan/compute.hpp"
#include "kernels/vulkan/context.hpp"

namespace nrmf::vk {

class Recorder {
 public:
  Recorder(Context& ctx, VkDescriptorSet set);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  void begin();
  // Push: the shader's constants struct (abi::*Push), matched to the pipeline's push size.
  template <typename Push>
  void dispatch(const Pipeline& p, const Push& push, uint32_t gx, uint32_t gy) {
    dispatch_bytes(p, &push, uint32_t(sizeof(Push)), gx, gy);
  }
  // Ends, submits and waits; records the device time when timestamps are supported.
  void submit();
  double last_device_seconds() const { return last_seconds_; }

 private:
  void dispatch_bytes(const Pipeline& p, const void* push, uint32_t bytes, uint32_t gx, uint32_t gy);
  Context& ctx_;
  VkDescriptorSet set_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  double last_seconds_ = -1;
};

}  // namespace nrmf::vk
