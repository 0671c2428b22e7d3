// Buffers (in memory chosen by its properties for their placement, mapped once for their
// lifetime where the host may reach them) and compute pipelines built from SPIR-V embedded in the
// binary (DESIGN §7: plain vkAllocateMemory suffices).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "kernels/vulkan/context.hpp"

namespace nrmf::vk {

// Shared: device and host (mapped; device-local where such memory is host-visible, as on lavapipe
// and integrated GPUs). Device: device-local only, reached by transfer commands. Host: staging,
// host-visible memory the device copies from and to, cached where it can be (the host reads back).
enum class Placement { Shared, Device, Host };

// The memory type among `type_bits` a buffer of that placement takes, or -1 when none can hold it.
// Pure: tested with the memory properties of devices this machine does not have.
int choose_memory_type(const VkPhysicalDeviceMemoryProperties& mp, uint32_t type_bits, Placement p);

class Buffer {
 public:
  Buffer(const Context& c, size_t bytes, Placement placement = Placement::Shared);
  ~Buffer();
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  VkBuffer handle() const { return buffer_; }
  float* data() const { return static_cast<float*>(mapped_); }  // null for Placement::Device
  size_t bytes() const { return bytes_; }
  VkBufferView texel_view() const { return view_; }  // the whole buffer as RGBA32F texels

 private:
  const Context& c_;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkBufferView view_ = VK_NULL_HANDLE;
  void* mapped_ = nullptr;
  size_t bytes_ = 0;
};

// A compute pipeline over descriptors of the given types (set 0, bindings 0..n-1) with push constants.
class Pipeline {
 public:
  Pipeline(const Context& c, const uint32_t* spirv, size_t words, const std::vector<VkDescriptorType>& bindings, uint32_t push_bytes,
           const std::string& name);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;
  VkPipeline handle() const { return pipeline_; }
  VkPipelineLayout layout() const { return layout_; }
  VkDescriptorSetLayout set_layout() const { return set_layout_; }
  uint32_t push_bytes() const { return push_bytes_; }

 private:
  void release();
  const Context& c_;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  uint32_t push_bytes_ = 0;
};

// The embedded shaders (generated at build time from shaders/*.comp by glslangValidator).
struct Spirv {
  const uint32_t* words;
  size_t count;
};
Spirv shader(const std::string& name);  // "dense_forward", ...; throws for unknown names

}  // namespace nrmf::vk
