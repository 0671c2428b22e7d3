// The Vulkan device layer (DESIGN §5/§7): instance and device creation, the device list
// `nrmf info` prints, selection by index or name (--vk-device / NRMF_VK_DEVICE, default: discrete
// > integrated > virtual > CPU), and the validation layer with a debug messenger on request.
#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace nrmf::vk {

struct DeviceInfo {
  int index = 0;
  std::string name, type, driver;
  uint32_t api_version = 0;
  uint64_t max_storage_buffer_range = 0;  // bytes one storage-buffer binding may span (0: not queried)
  uint64_t max_texel_elements = 0;        // texels one texel-buffer view may span (0: not queried)
  uint64_t max_allocation_bytes = 0;      // one vkAllocateMemory at most (0: not queried)
  uint64_t device_local_bytes = 0;        // the largest device-local heap
  uint32_t subgroup_size = 0;
  uint32_t max_group_count[3] = {0, 0, 0};
  bool staging = false;  // device-local buffers behind staging copies (set by the Context that opened it)
  std::string api_string() const;
  // The bytes a work buffer (one storage and one RGBA32F texel view over it) may take here.
  uint64_t max_work_bytes() const;
};

// Where buffers live (DESIGN §7): mapped memory the device and the host share, or device-local
// memory filled and read through host-visible staging buffers (discrete GPUs, whose local memory
// the host reaches, if at all, through a slow window).
enum class Staging { Auto, On, Off };
// Auto: staging on a discrete GPU, mapped memory elsewhere; NRMF_VK_STAGING=1|0 overrides Auto.
bool wants_staging(Staging s, const std::string& device_type);

struct ContextOptions {
  std::string device;       // index or name substring; empty: NRMF_VK_DEVICE, else by preference
  bool validation = false;  // also enabled by NRMF_VK_VALIDATION=1
  bool quiet = false;       // no notice line when a CPU device is chosen
  Staging staging = Staging::Auto;
};

// Lists the physical devices; throws nrmf::Error when Vulkan itself is unavailable.
std::vector<DeviceInfo> list_devices();

class Context {
 public:
  explicit Context(const ContextOptions& o);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const DeviceInfo& device_info() const { return info_; }
  VkDevice device() const { return device_; }
  VkPhysicalDevice physical() const { return physical_; }
  VkQueue queue() const { return queue_; }
  VkCommandPool command_pool() const { return pool_; }
  const VkPhysicalDeviceMemoryProperties& memory_properties() const { return memory_; }
  bool staging() const { return info_.staging; }
  bool validation_enabled() const { return validation_; }
  // Messages of severity error seen by the debug messenger since creation.
  int validation_errors() const;
  double timestamp_period_ns() const { return timestamp_period_; }
  bool timestamps_supported() const { return timestamps_; }

 private:
  void release();
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  uint32_t family_ = 0;
  DeviceInfo info_;
  VkPhysicalDeviceMemoryProperties memory_{};
  bool validation_ = false, timestamps_ = false;
  double timestamp_period_ = 1.0;
  std::shared_ptr<int> errors_;
};

// Throws nrmf::Error("vulkan: <what> failed (VkResult n)") unless r is VK_SUCCESS.
void check(VkResult r, const char* what);

}  // namespace nrmf::vk
