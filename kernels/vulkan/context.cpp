// Vulkan instance/device setup with clear errors; nothing here crashes when no device exists.
#include "kernels/vulkan/context.hpp"

#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cstring>

#include "kernels/error.hpp"

namespace nrmf::vk {

void check(VkResult r, const char* what) {
  if (r != VK_SUCCESS) throw Error(std::string("vulkan: ") + what + " failed (VkResult " + std::to_string(int(r)) + ")");
}

std::string DeviceInfo::api_string() const {
  return std::to_string(VK_API_VERSION_MAJOR(api_version)) + "." + std::to_string(VK_API_VERSION_MINOR(api_version)) + "." +
         std::to_string(VK_API_VERSION_PATCH(api_version));
}

uint64_t DeviceInfo::max_work_bytes() const {
  uint64_t m = UINT64_MAX;
  if (max_storage_buffer_range) m = std::min(m, max_storage_buffer_range);
  if (max_texel_elements) m = std::min(m, max_texel_elements * 16);
  if (max_allocation_bytes) m = std::min(m, max_allocation_bytes);
  // A quarter of local memory at most: the parameters, the staging buffers and other programs need the rest.
  if (device_local_bytes) m = std::min(m, device_local_bytes / 4);
  return m;
}

bool wants_staging(Staging s, const std::string& device_type) {
  if (s == Staging::Auto) {
    const char* e = std::getenv("NRMF_VK_STAGING");
    if (e && std::strcmp(e, "1") == 0) return true;
    if (e && std::strcmp(e, "0") == 0) return false;
    return device_type == "discrete";
  }
  return s == Staging::On;
}

namespace {

const char* type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return "cpu";
    default:
      return "other";
  }
}

int preference(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return 1;
    default:
      return 0;
  }
}

VkInstance make_instance(bool validation, std::string* layer) {
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "nrmf";
  app.apiVersion = VK_API_VERSION_1_1;
  std::vector<const char*> layers, exts;
  if (validation) {
    uint32_t n = 0;
    vkEnumerateInstanceLayerProperties(&n, nullptr);
    std::vector<VkLayerProperties> props(n);
    vkEnumerateInstanceLayerProperties(&n, props.data());
    // Whatever validation layer the loader offers (Khronos' first), never a hard-coded legacy name.
    for (const auto& p : props)
      if (std::strstr(p.layerName, "validation") && (layer->empty() || std::strstr(p.layerName, "KHRONOS"))) *layer = p.layerName;
    if (!layer->empty()) layers.push_back(layer->c_str());
    uint32_t ne = 0;
    vkEnumerateInstanceExtensionProperties(nullptr, &ne, nullptr);
    std::vector<VkExtensionProperties> ep(ne);
    vkEnumerateInstanceExtensionProperties(nullptr, &ne, ep.data());
    for (const auto& e : ep)
      if (std::strcmp(e.extensionName, VK_EXT_DEBUG_UTILS_EXTENSION_NAME) == 0) exts.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  VkInstanceCreateInfo ci{};
  ci.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  ci.pApplicationInfo = &app;
  ci.enabledLayerCount = uint32_t(layers.size());
  ci.ppEnabledLayerNames = layers.data();
  ci.enabledExtensionCount = uint32_t(exts.size());
  ci.ppEnabledExtensionNames = exts.data();
  VkInstance inst = VK_NULL_HANDLE;
  const VkResult r = vkCreateInstance(&ci, nullptr, &inst);
  if (r != VK_SUCCESS) throw Error("vulkan: no Vulkan driver could be loaded (vkCreateInstance returned " + std::to_string(int(r)) + ")");
#ifdef NRMF_SANITIZED
  // lavapipe keeps a heap block in a static; once the loader unloads the driver (vkDestroyInstance)
  // LeakSanitizer no longer sees the pointer and reports a leak from an unknown module. Keeping the
  // driver mapped keeps the block reachable (seen on AVX2 machines).
  dlopen("libvulkan_lvp.so", RTLD_LAZY | RTLD_NOLOAD | RTLD_NODELETE);
#endif
  return inst;
}

VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity, VkDebugUtilsMessageTypeFlagsEXT,
                                          const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) {
    ++*static_cast<int*>(user);
    std::fprintf(stderr, "nrmf: vulkan validation: %s\n", data->pMessage);
  }
  return VK_FALSE;
}

std::vector<VkPhysicalDevice> physical_devices(VkInstance inst) {
  uint32_t n = 0;
  vkEnumeratePhysicalDevices(inst, &n, nullptr);
  std::vector<VkPhysicalDevice> d(n);
  vkEnumeratePhysicalDevices(inst, &n, d.data());
  return d;
}

DeviceInfo describe(VkPhysicalDevice p, int index) {
  VkPhysicalDeviceDriverProperties drv{};
  drv.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES;
  VkPhysicalDeviceSubgroupProperties sg{};
  sg.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES;
  sg.pNext = &drv;
  VkPhysicalDeviceMaintenance3Properties m3{};
  m3.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES;
  m3.pNext = &sg;
  VkPhysicalDeviceProperties2 props{};
  props.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  props.pNext = &m3;
  vkGetPhysicalDeviceProperties2(p, &props);
  VkPhysicalDeviceMemoryProperties mp;
  vkGetPhysicalDeviceMemoryProperties(p, &mp);
  DeviceInfo i;
  i.index = index;
  i.name = props.properties.deviceName;
  i.type = type_name(props.properties.deviceType);
  i.driver = drv.driverName[0] ? std::string(drv.driverName) + " " + drv.driverInfo : "unknown";
  i.api_version = props.properties.apiVersion;
  const VkPhysicalDeviceLimits& lim = props.properties.limits;
  i.max_storage_buffer_range = lim.maxStorageBufferRange;
  i.max_texel_elements = lim.maxTexelBufferElements;
  i.max_allocation_bytes = m3.maxMemoryAllocationSize;
  for (int k = 0; k < 3; ++k) i.max_group_count[k] = lim.maxComputeWorkGroupCount[k];
  i.subgroup_size = sg.subgroupSize;
  for (uint32_t h = 0; h < mp.memoryHeapCount; ++h)
    if (mp.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
      i.device_local_bytes = std::max(i.device_local_bytes, mp.memoryHeaps[h].size);
  return i;
}

std::string listing(const std::vector<DeviceInfo>& d) {
  if (d.empty()) return "no Vulkan devices were found";
  std::string s = "found:";
  for (const auto& x : d) s += " [" + std::to_string(x.index) + "] " + x.name + " (" + x.type + ")";
  return s;
}

}  // namespace

std::vector<DeviceInfo> list_devices() {
  std::string layer;
  VkInstance inst = make_instance(false, &layer);
  std::vector<DeviceInfo> out;
  const auto devs = physical_devices(inst);
  for (size_t i = 0; i < devs.size(); ++i) out.push_back(describe(devs[i], int(i)));
  vkDestroyInstance(inst, nullptr);
  return out;
}

Context::Context(const ContextOptions& o) : errors_(std::make_shared<int>(0)) {
  const char* env_val = std::getenv("NRMF_VK_VALIDATION");
  validation_ = o.validation || (env_val && std::strcmp(env_val, "1") == 0);
  std::string layer;
  instance_ = make_instance(validation_, &layer);
  try {
    if (validation_ && layer.empty()) std::fprintf(stderr, "nrmf: notice: no Vulkan validation layer is installed; running without\n");
    validation_ = validation_ && !layer.empty();
    if (validation_) {
      auto create =
          reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
      if (create) {
        VkDebugUtilsMessengerCreateInfoEXT mi{};
        mi.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
        mi.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT;
        mi.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                         VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
        mi.pfnUserCallback = on_message;
        mi.pUserData = errors_.get();
        check(create(instance_, &mi, nullptr, &messenger_), "vkCreateDebugUtilsMessengerEXT");
      }
    }
    const auto devs = physical_devices(instance_);
    std::vector<DeviceInfo> infos;
    for (size_t i = 0; i < devs.size(); ++i) infos.push_back(describe(devs[i], int(i)));
    if (devs.empty()) throw Error("vulkan: no Vulkan devices were found");
    std::string want = o.device;
    if (want.empty()) {
      const char* e = std::getenv("NRMF_VK_DEVICE");
      if (e) want = e;
    }
    int pick = -1;
    if (!want.empty()) {
      char* end = nullptr;
      const long idx = std::strtol(want.c_str(), &end, 10);
      if (end && *end == '\0') {
        if (idx < 0 || idx >= long(devs.size())) throw Error("vulkan: device index " + want + " does not exist; " + listing(infos));
        pick = int(idx);
      } else {
        for (const auto& d : infos)
          if (d.name.find(want) != std::string::npos) {
            pick = d.index;
            break;
          }
        if (pick < 0) throw Error("vulkan: no device named '" + want + "'; " + listing(infos));
      }
    } else {
      int best = -1;
      for (size_t i = 0; i < devs.size(); ++i) {
        VkPhysicalDeviceProperties p;
        vkGetPhysicalDeviceProperties(devs[i], &p);
        if (preference(p.deviceType) > best) best = preference(p.deviceType), pick = int(i);
      }
    }
    physical_ = devs[pick];
    info_ = infos[pick];
    info_.staging = wants_staging(o.staging, info_.type);
    vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
    if (info_.type == "cpu" && !o.quiet)
      std::fprintf(stderr, "nrmf: notice: Vulkan device is a CPU implementation (%s)\n", info_.name.c_str());

    uint32_t nf = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(physical_, &nf, nullptr);
    std::vector<VkQueueFamilyProperties> fams(nf);
    vkGetPhysicalDeviceQueueFamilyProperties(physical_, &nf, fams.data());
    bool found = false;
    for (uint32_t i = 0; i < nf && !found; ++i)
      if (fams[i].queueFlags & VK_QUEUE_COMPUTE_BIT) family_ = i, found = true;
    if (!found) throw Error("vulkan: device '" + info_.name + "' has no compute queue");
    timestamps_ = fams[family_].timestampValidBits > 0;
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(physical_, &props);
    timestamp_period_ = props.limits.timestampPeriod;
    const float priority = 1.0f;
    VkDeviceQueueCreateInfo qi{};
    qi.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
    qi.queueFamilyIndex = family_;
    qi.queueCount = 1;
    qi.pQueuePriorities = &priority;
    VkDeviceCreateInfo di{};
    di.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
    di.queueCreateInfoCount = 1;
    di.pQueueCreateInfos = &qi;
    check(vkCreateDevice(physical_, &di, nullptr, &device_), "vkCreateDevice");
    vkGetDeviceQueue(device_, family_, 0, &queue_);
    VkCommandPoolCreateInfo pi{};
    pi.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
    pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pi.queueFamilyIndex = family_;
    check(vkCreateCommandPool(device_, &pi, nullptr, &pool_), "vkCreateCommandPool");
  } catch (...) {
    release();
    throw;
  }
}

Context::~Context() { release(); }

void Context::release() {
  if (pool_) vkDestroyCommandPool(device_, pool_, nullptr);
  if (device_) vkDestroyDevice(device_, nullptr);
  if (messenger_) {
    auto destroy =
        reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
  }
  if (instance_) vkDestroyInstance(instance_, nullptr);
  pool_ = VK_NULL_HANDLE, device_ = VK_NULL_HANDLE, messenger_ = VK_NULL_HANDLE, instance_ = VK_NULL_HANDLE;
}

int Context::validation_errors() const { return *errors_; }

}  // namespace nrmf::vk
