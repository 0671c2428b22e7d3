// Buffer and pipeline creation for the Vulkan backend.
#include "kernels/vulkan/compute.hpp"

#include "kernels/error.hpp"

namespace nrmf::vk {

int choose_memory_type(const VkPhysicalDeviceMemoryProperties& mp, uint32_t type_bits, Placement p) {
  constexpr VkMemoryPropertyFlags kLocal = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, kVisible = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT,
                                  kCoherent = VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, kCached = VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
  const VkMemoryPropertyFlags need = p == Placement::Device ? kLocal : kVisible | kCoherent;
  int best = -1;
  double best_score = -1;
  for (uint32_t i = 0; i < mp.memoryTypeCount; ++i) {
    const VkMemoryPropertyFlags f = mp.memoryTypes[i].propertyFlags;
    if (!(type_bits & (1u << i)) || (f & need) != need) continue;
    // Device: the big local heap, not the host-visible window into it (256 MB without resizable
    // BAR). Host: system memory, cached for the read-backs. Shared: local where the host sees it.
    double score = 0;
    if (p == Placement::Device) score = (f & kVisible) ? 0 : 2;
    if (p == Placement::Host) score = ((f & kLocal) ? 0 : 2) + ((f & kCached) ? 1 : 0);
    if (p == Placement::Shared) score = ((f & kLocal) ? 2 : 0) + ((f & kCached) ? 1 : 0);
    // Ties: the larger heap, as a fraction below one step of the score.
    score += double(mp.memoryHeaps[mp.memoryTypes[i].heapIndex].size) / 1e15;
    if (score > best_score) best_score = score, best = int(i);
  }
  return best;
}

Buffer::Buffer(const Context& c, size_t bytes, Placement placement) : c_(c), bytes_(bytes) {
  VkBufferCreateInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  bi.size = bytes;
  bi.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
             VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  check(vkCreateBuffer(c.device(), &bi, nullptr, &buffer_), "vkCreateBuffer");
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(c.device(), buffer_, &req);
  VkMemoryAllocateInfo ai{};
  ai.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  ai.allocationSize = req.size;
  const int type = choose_memory_type(c.memory_properties(), req.memoryTypeBits, placement);
  if (type < 0) {
    vkDestroyBuffer(c.device(), buffer_, nullptr);
    throw Error(std::string("vulkan: no ") + (placement == Placement::Device ? "device-local" : "host-visible coherent") +
                " memory for a buffer on '" + c.device_info().name + "'");
  }
  ai.memoryTypeIndex = uint32_t(type);
  const VkResult r = vkAllocateMemory(c.device(), &ai, nullptr, &memory_);
  if (r != VK_SUCCESS) {
    vkDestroyBuffer(c.device(), buffer_, nullptr);
    throw Error("vulkan: cannot allocate " + std::to_string(bytes >> 20) + " MiB of device memory");
  }
  check(vkBindBufferMemory(c.device(), buffer_, memory_, 0), "vkBindBufferMemory");
  if (placement != Placement::Device) check(vkMapMemory(c.device(), memory_, 0, VK_WHOLE_SIZE, 0, &mapped_), "vkMapMemory");
  // The layer shaders fetch RGBA32F texels (shaders/layer_tile.glsl); a mandatory format for texel buffers.
  VkBufferViewCreateInfo vi{};
  vi.sType = VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO;
  vi.buffer = buffer_;
  vi.format = VK_FORMAT_R32G32B32A32_SFLOAT;
  vi.range = bytes / 16 * 16;
  check(vkCreateBufferView(c.device(), &vi, nullptr, &view_), "vkCreateBufferView");
}

Buffer::~Buffer() {
  if (view_) vkDestroyBufferView(c_.device(), view_, nullptr);
  if (mapped_) vkUnmapMemory(c_.device(), memory_);
  if (buffer_) vkDestroyBuffer(c_.device(), buffer_, nullptr);
  if (memory_) vkFreeMemory(c_.device(), memory_, nullptr);
}

Pipeline::Pipeline(const Context& c, const uint32_t* spirv, size_t words, const std::vector<VkDescriptorType>& bindings,
                   uint32_t push_bytes, const std::string& name)
    : c_(c), push_bytes_(push_bytes) {
  try {
    VkShaderModuleCreateInfo si{};
    si.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
    si.codeSize = words * 4;
    si.pCode = spirv;
    check(vkCreateShaderModule(c.device(), &si, nullptr, &module_), ("vkCreateShaderModule " + name).c_str());
    std::vector<VkDescriptorSetLayoutBinding> b(bindings.size());
    for (size_t i = 0; i < b.size(); ++i) b[i] = {uint32_t(i), bindings[i], 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    VkDescriptorSetLayoutCreateInfo li{};
    li.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
    li.bindingCount = uint32_t(b.size());
    li.pBindings = b.data();
    check(vkCreateDescriptorSetLayout(c.device(), &li, nullptr, &set_layout_), "vkCreateDescriptorSetLayout");
    VkPushConstantRange pr{VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes};
    VkPipelineLayoutCreateInfo pli{};
    pli.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
    pli.setLayoutCount = 1;
    pli.pSetLayouts = &set_layout_;
    pli.pushConstantRangeCount = push_bytes ? 1 : 0;
    pli.pPushConstantRanges = &pr;
    check(vkCreatePipelineLayout(c.device(), &pli, nullptr, &layout_), "vkCreatePipelineLayout");
    VkComputePipelineCreateInfo ci{};
    ci.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
    ci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_COMPUTE_BIT, module_, "main", nullptr};
    ci.layout = layout_;
    check(vkCreateComputePipelines(c.device(), VK_NULL_HANDLE, 1, &ci, nullptr, &pipeline_), ("vkCreateComputePipelines " + name).c_str());
  } catch (...) {
    release();  // a half-built pipeline gives back what it created
    throw;
  }
}

Pipeline::~Pipeline() { release(); }

void Pipeline::release() {
  if (pipeline_) vkDestroyPipeline(c_.device(), pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(c_.device(), layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(c_.device(), set_layout_, nullptr);
  if (module_) vkDestroyShaderModule(c_.device(), module_, nullptr);
  pipeline_ = VK_NULL_HANDLE, layout_ = VK_NULL_HANDLE, set_layout_ = VK_NULL_HANDLE, module_ = VK_NULL_HANDLE;
}

}  // namespace nrmf::vk
