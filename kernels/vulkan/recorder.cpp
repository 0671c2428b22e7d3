// The command buffer, fence, barriers and timestamp queries of recorder.hpp.
#include "kernels/vulkan/recorder.hpp"

#include "kernels/error.hpp"

namespace nrmf::vk {

namespace {
constexpr uint32_t kQueries = 4;
constexpr VkAccessFlags kAnyWrite = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
constexpr VkAccessFlags kAnyAccess =
    VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
constexpr VkPipelineStageFlags kWork = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
}  // namespace

Recorder::Recorder(Context& ctx, VkDescriptorSet set) : ctx_(ctx), set_(set) {
  VkCommandBufferAllocateInfo ci{};
  ci.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  ci.commandPool = ctx_.command_pool();
  ci.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ci.commandBufferCount = 1;
  check(vkAllocateCommandBuffers(ctx_.device(), &ci, &cmd_), "vkAllocateCommandBuffers");
  VkFenceCreateInfo fi{};
  fi.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
  check(vkCreateFence(ctx_.device(), &fi, nullptr, &fence_), "vkCreateFence");
  if (ctx_.timestamps_supported()) {
    VkQueryPoolCreateInfo qi{};
    qi.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
    qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qi.queryCount = kQueries;
    check(vkCreateQueryPool(ctx_.device(), &qi, nullptr, &queries_), "vkCreateQueryPool");
  }
}

Recorder::~Recorder() {
  VkDevice d = ctx_.device();
  if (queries_) vkDestroyQueryPool(d, queries_, nullptr);
  if (fence_) vkDestroyFence(d, fence_, nullptr);
  if (cmd_) vkFreeCommandBuffers(d, ctx_.command_pool(), 1, &cmd_);
}

void Recorder::barrier(VkPipelineStageFlags src, VkAccessFlags src_access, VkPipelineStageFlags dst, VkAccessFlags dst_access) {
  VkMemoryBarrier mb{};
  mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  mb.srcAccessMask = src_access;
  mb.dstAccessMask = dst_access;
  vkCmdPipelineBarrier(cmd_, src, dst, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

void Recorder::begin() {
  check(vkResetCommandBuffer(cmd_, 0), "vkResetCommandBuffer");
  VkCommandBufferBeginInfo b{};
  b.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  b.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  check(vkBeginCommandBuffer(cmd_, &b), "vkBeginCommandBuffer");
  if (queries_) {
    vkCmdResetQueryPool(cmd_, queries_, 0, kQueries);
    vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, 0);
  }
  // What the previous submission wrote or read is done before this one touches the buffers.
  barrier(kWork, kAnyWrite, kWork, kAnyAccess);
  phase_ = Phase::Start;
  compute_started_ = compute_ended_ = false;
}

void Recorder::end_compute() {
  if (compute_started_ && !compute_ended_ && queries_) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, 2);
  compute_ended_ = compute_started_;
}

void Recorder::enter_transfer() {
  if (phase_ == Phase::Compute) {
    end_compute();
    barrier(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
            VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT);
  }
  phase_ = Phase::Transfer;
}

void Recorder::copy(VkBuffer src, VkBuffer dst, const VkBufferCopy& region) {
  enter_transfer();
  vkCmdCopyBuffer(cmd_, src, dst, 1, &region);
}

void Recorder::fill_zero(VkBuffer dst) {
  enter_transfer();
  vkCmdFillBuffer(cmd_, dst, 0, VK_WHOLE_SIZE, 0);
  // Copies that follow may write into what the fill wrote.
  barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
          VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT);
}

void Recorder::dispatch_bytes(const Pipeline& p, const void* push, uint32_t bytes, uint32_t gx, uint32_t gy) {
  if (bytes != p.push_bytes())
    throw Error("vulkan: push constants of " + std::to_string(bytes) + " bytes for a pipeline that takes " +
                std::to_string(p.push_bytes()));
  if (phase_ == Phase::Transfer)
    barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
            VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
  if (!compute_started_ && queries_) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_TRANSFER_BIT, queries_, 1);
  compute_started_ = true;
  phase_ = Phase::Compute;
  vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, p.handle());
  vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout(), 0, 1, &set_, 0, nullptr);
  vkCmdPushConstants(cmd_, p.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, bytes, push);
  vkCmdDispatch(cmd_, gx, gy, 1);
  // Every dispatch reads what the previous ones wrote.
  barrier(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
          VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
}

void Recorder::submit() {
  end_compute();
  // The host reads mapped memory (the work buffer, or the staging buffers the copies filled).
  barrier(kWork, kAnyWrite, VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
  if (queries_) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, 3);
  check(vkEndCommandBuffer(cmd_), "vkEndCommandBuffer");
  VkSubmitInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  check(vkQueueSubmit(ctx_.queue(), 1, &si, fence_), "vkQueueSubmit");
  check(vkWaitForFences(ctx_.device(), 1, &fence_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
  check(vkResetFences(ctx_.device(), 1, &fence_), "vkResetFences");
  if (!queries_) return;
  // Queries a submission never wrote (no dispatch) are not waited for: they stay unavailable.
  uint64_t t[2 * kQueries] = {};
  vkGetQueryPoolResults(ctx_.device(), queries_, 0, kQueries, sizeof t, t, 16,
                        VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WITH_AVAILABILITY_BIT);
  const double ns = ctx_.timestamp_period_ns() * 1e-9;
  if (t[1] && t[7]) device_seconds_ += double(t[6] - t[0]) * ns;
  if (compute_ended_ && t[3] && t[5]) compute_seconds_ += double(t[4] - t[2]) * ns;
}

}  // namespace nrmf::vk
