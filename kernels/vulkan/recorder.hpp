// Command recording and submission for one evaluator: a primary command buffer with a fence
// and, where the queue has them, four timestamp queries (start, compute start, compute end, end);
// every dispatch binds one descriptor set, pushes its shader's typed constants
// (kernels/vulkan/shader_abi.hpp) and is followed by a compute-to-compute barrier; copies between
// dispatches get the transfer barriers they need.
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
  void copy(VkBuffer src, VkBuffer dst, const VkBufferCopy& region);
  void fill_zero(VkBuffer dst);
  // Ends, submits and waits; adds the submission's device time to the totals when timestamps are supported.
  void submit();

  // Device time (all of it, and the dispatches' part without the copies) of the submissions since
  // the last reset_times(); -1 where the queue has no timestamps.
  void reset_times() { device_seconds_ = compute_seconds_ = 0; }
  double device_seconds() const { return queries_ ? device_seconds_ : -1; }
  double compute_seconds() const { return queries_ ? compute_seconds_ : -1; }

 private:
  enum class Phase { Start, Transfer, Compute };
  void dispatch_bytes(const Pipeline& p, const void* push, uint32_t bytes, uint32_t gx, uint32_t gy);
  void barrier(VkPipelineStageFlags src, VkAccessFlags src_access, VkPipelineStageFlags dst, VkAccessFlags dst_access);
  void enter_transfer();
  void end_compute();
  Context& ctx_;
  VkDescriptorSet set_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  Phase phase_ = Phase::Start;
  bool compute_started_ = false, compute_ended_ = false;
  double device_seconds_ = 0, compute_seconds_ = 0;
};

}  // namespace nrmf::vk
