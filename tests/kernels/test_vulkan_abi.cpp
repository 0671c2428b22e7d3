// The Vulkan backend's host side without a device: every shader's push-constant
// block matches its C++ struct member for member, the device layout puts each weight, its
// transpose, each bias and the encoder table where the shaders read them, and buffers take the
// memory their placement wants on devices this machine does not have.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <regex>
#include <sstream>

#include <cstdlib>

#include "kernels/vulkan/compute.hpp"
#include "kernels/vulkan/device_layout.hpp"
#include "kernels/vulkan/shader_abi.hpp"
#include "random_net.hpp"

using namespace nrmf;

namespace {

// The shader's `layout(push_constant) uniform Push { ... } pc;` as "type name;" per member.
std::string push_block(const std::string& shader) {
  std::ifstream in(std::string(NRMF_SOURCE_DIR) + "/shaders/" + shader + ".comp");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string src = std::regex_replace(ss.str(), std::regex("//[^\n]*"), "");
  std::smatch m;
  if (!std::regex_search(src, m, std::regex(R"(layout\s*\(\s*push_constant\s*\)\s*uniform\s+Push\s*\{([^}]*)\})")))
    return "(no push block)";
  std::string out;
  std::stringstream decls(m[1].str());
  std::string decl;
  while (std::getline(decls, decl, ';')) {
    std::stringstream words(std::regex_replace(decl, std::regex(","), " "));
    std::string type, name;
    if (!(words >> type)) continue;
    while (words >> name) out += type + " " + name + ";";
  }
  return out;
}

template <typename Push>
void expect_matches() {
  EXPECT_EQ(push_block(Push::kShader), std::string(Push::kBlock)) << "shaders/" << Push::kShader << ".comp";
  EXPECT_EQ(sizeof(Push), 4 * Push::kMembers);
}

}  // namespace

TEST(ShaderAbi, PushBlocksMatchTheShaders) {
  expect_matches<vk::abi::DenseForwardPush>();
  expect_matches<vk::abi::DenseBackwardPush>();
  expect_matches<vk::abi::EncoderForwardPush>();
  expect_matches<vk::abi::EncoderBackwardPush>();
  expect_matches<vk::abi::AffinePush>();
  expect_matches<vk::abi::ProjectionStatusPush>();
  expect_matches<vk::abi::PoseStepPush>();
  expect_matches<vk::abi::MotionStepPush>();
}

// The three fields at the full capacity, and the trajectory field's network under lavapipe's
// 128 MB storage-buffer range, which halves the capacity until the work buffer fits.
TEST(DeviceLayout, WorkRegionsAreAlignedAndDisjoint) {
  for (int in_dim : {4, 7, 10, 63}) {
    const mlp::FieldNet n = in_dim > 10 ? test::random_trajectory_net(in_dim / 3, 5) : test::random_net(in_dim, 5);
    const uint64_t range = uint64_t(1) << 27;
    const vk::DeviceLayout l(n, range);
    const size_t C = l.ld;
    EXPECT_LE(l.work_floats * 4, range);
    if (in_dim <= 10) {
      EXPECT_EQ(l.capacity, vk::DeviceLayout::kCapacity);
      EXPECT_EQ(l.ld, vk::DeviceLayout::kLd);
    } else {
      EXPECT_LT(l.capacity, vk::DeviceLayout::kCapacity);
      EXPECT_GT(vk::DeviceLayout(n, 2 * l.work_floats * 4 + 1).capacity, l.capacity) << "the largest capacity that fits";
    }
    EXPECT_GE(l.ld, l.capacity + 16);
    std::vector<std::pair<uint32_t, size_t>> r = {
        {l.mean, l.D},    {l.scale, l.D},    {l.zeros, l.D},        {l.ones, 1},           {l.zero_rows, C * l.F},
        {l.X, C * l.D},   {l.XN, C * l.D},   {l.HC, C * l.J * l.F}, {l.S2, C * l.J * l.F}, {l.GHC, C * l.J * l.F},
        {l.GXN, C * l.D}, {l.DFDX, C * l.D}, {l.DONE, C},           {l.LAST, C},           {l.FINAL, C},
        {l.ITERS, C},     {l.INIT, C},       {l.PREV, C * l.D}};
    for (int j = 0; j < l.J; ++j) r.insert(r.end(), {{l.A1[j], C * l.H}, {l.S1[j], C * l.H}, {l.GA1[j], C * l.H}});
    for (int k = 0; k < l.L; ++k) {
      const size_t w = size_t(n.dec[k].out);
      r.insert(r.end(), {{l.DA[k], C * w}, {l.DS[k], C * w}, {l.GD[k], C * w}});
    }
    std::sort(r.begin(), r.end());
    for (size_t i = 0; i < r.size(); ++i) {
      EXPECT_EQ(r[i].first % 4, 0u) << "region " << i << " does not start on a texel";
      const size_t end = r[i].first + r[i].second;
      EXPECT_LE(end, i + 1 < r.size() ? size_t(r[i + 1].first) : l.work_floats) << "region " << i << " overlaps the next";
    }
  }
}

TEST(DeviceLayout, WeightsTransposesBiasesAndTableLandWhereTheShadersReadThem) {
  const mlp::FieldNet n = test::random_net(7, 9);
  const vk::DeviceLayout l(n);
  std::vector<float> buf(l.param_floats, -1.0f);
  l.write_weights(n, buf.data());
  l.write_table(n, buf.data());
  for (const auto* layers : {&l.enc1, &l.enc2, &l.dec})
    for (const vk::DevLayer& d : *layers) {
      const mlp::LayerView& v = d.src;
      ASSERT_EQ(d.w % 4, 0u);
      ASSERT_EQ(d.wt % 4, 0u);
      ASSERT_EQ(d.rs % 4, 0u);
      ASSERT_EQ(d.cols % 4, 0u);
      for (int o = 0; o < v.out; ++o) {
        for (int k = 0; k < v.in; ++k) {
          const float p = n.params[v.w + size_t(o) * v.in + k];
          const uint32_t col = uint32_t(k) < d.in_a ? uint32_t(k) : d.pa + uint32_t(k) - d.in_a;
          ASSERT_EQ(buf[d.w + size_t(o) * d.rs + col], p) << "W(" << o << "," << k << ")";
          ASSERT_EQ(buf[d.wt + size_t(k) * d.cols + o], p) << "W^T(" << k << "," << o << ")";
        }
        // The padding between and after the input segments reads as zeros.
        for (uint32_t c = d.in_a; c < d.pa; ++c) ASSERT_EQ(buf[d.w + size_t(o) * d.rs + c], 0.0f);
        for (uint32_t c = d.pa + uint32_t(v.in) - d.in_a; c < d.rs; ++c) ASSERT_EQ(buf[d.w + size_t(o) * d.rs + c], 0.0f);
        ASSERT_EQ(buf[d.b + o], n.params[v.b + o]);
      }
    }
  for (int j = 0; j < l.J; ++j) {
    const float* t = &buf[size_t(l.table) * 4 + size_t(j) * 12];
    EXPECT_EQ(t[0], float(l.enc1[j].w / 4));
    EXPECT_EQ(t[1], float(l.enc1[j].b));
    EXPECT_EQ(t[2], float(l.enc2[j].w / 4));
    EXPECT_EQ(t[3], float(l.enc2[j].b));
    EXPECT_EQ(t[4], float(l.A1[j] / 4));
    EXPECT_EQ(t[7], float(n.spec.parents[j]));
    EXPECT_EQ(t[8], float(l.enc1[j].wt / 4));
    EXPECT_EQ(t[9], float(l.enc2[j].wt / 4));
  }
}

// A discrete GPU's capacity, and the limit that offsets stay exact in a float: the trajectory
// field's network at 16,384 samples would pass 2^24 texels, so the capacity halves without any
// device limit asking for it.
TEST(DeviceLayout, DiscreteCapacityStaysWithinFloatExactOffsets) {
  const vk::DeviceLayout pose(test::random_net(4, 5), UINT64_MAX, vk::DeviceLayout::kDiscreteCapacity);
  EXPECT_EQ(pose.capacity, vk::DeviceLayout::kDiscreteCapacity);
  EXPECT_EQ(pose.ld, pose.capacity + 16);
  const vk::DeviceLayout traj(test::random_trajectory_net(21, 5), UINT64_MAX, vk::DeviceLayout::kDiscreteCapacity);
  EXPECT_LT(traj.work_floats / 4, size_t(1) << 24);
  EXPECT_LT(traj.capacity, vk::DeviceLayout::kDiscreteCapacity);
  // Staging holds one submission's traffic: inputs in and gradients out at the full capacity.
  EXPECT_GE(pose.staging_floats(), 2 * size_t(pose.capacity) * pose.D + 5 * size_t(pose.capacity));
}

namespace {

// Memory properties as three kinds of device report them (vulkaninfo of each), heaps in bytes.
struct FakeMemory {
  VkPhysicalDeviceMemoryProperties mp{};
  uint32_t add_heap(uint64_t bytes, bool local) {
    mp.memoryHeaps[mp.memoryHeapCount] = {bytes, local ? VkMemoryHeapFlags(VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) : 0u};
    return mp.memoryHeapCount++;
  }
  void add_type(VkMemoryPropertyFlags f, uint32_t heap) { mp.memoryTypes[mp.memoryTypeCount++] = {f, heap}; }
};

constexpr VkMemoryPropertyFlags kLocal = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, kVisible = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT,
                                kCoherent = VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, kCached = VK_MEMORY_PROPERTY_HOST_CACHED_BIT;

}  // namespace

TEST(DeviceMemory, EachPlacementTakesTheMemoryItsTrafficWants) {
  // An NVIDIA discrete GPU: VRAM, system memory (coherent, and coherent + cached), the 256 MB BAR.
  FakeMemory nv;
  const uint32_t vram = nv.add_heap(80ull << 30, true), sys = nv.add_heap(64ull << 30, false), bar = nv.add_heap(256ull << 20, true);
  nv.add_type(0, sys);
  nv.add_type(kLocal, vram);
  nv.add_type(kVisible | kCoherent, sys);
  nv.add_type(kVisible | kCoherent | kCached, sys);
  nv.add_type(kLocal | kVisible | kCoherent, bar);
  EXPECT_EQ(vk::choose_memory_type(nv.mp, ~0u, vk::Placement::Device), 1) << "VRAM, not the BAR window";
  EXPECT_EQ(vk::choose_memory_type(nv.mp, ~0u, vk::Placement::Host), 3) << "cached system memory for read-backs";
  EXPECT_EQ(vk::choose_memory_type(nv.mp, ~0u, vk::Placement::Shared), 4) << "the BAR: local and host-visible";
  // A buffer's memoryTypeBits rule out types: without the cached one, plain coherent system memory.
  EXPECT_EQ(vk::choose_memory_type(nv.mp, ~0u & ~(1u << 3), vk::Placement::Host), 2);
  EXPECT_EQ(vk::choose_memory_type(nv.mp, 1u << 0, vk::Placement::Device), -1) << "no type left";

  // lavapipe: one heap, one type that is everything at once.
  FakeMemory lvp;
  lvp.add_type(kLocal | kVisible | kCoherent | kCached, lvp.add_heap(8ull << 30, true));
  for (auto p : {vk::Placement::Device, vk::Placement::Host, vk::Placement::Shared}) EXPECT_EQ(vk::choose_memory_type(lvp.mp, ~0u, p), 0);

  // An integrated GPU without cached memory: local and visible is the only choice for every placement.
  FakeMemory igpu;
  const uint32_t h = igpu.add_heap(16ull << 30, true);
  igpu.add_type(kLocal, h);
  igpu.add_type(kLocal | kVisible | kCoherent, h);
  EXPECT_EQ(vk::choose_memory_type(igpu.mp, ~0u, vk::Placement::Device), 0);
  EXPECT_EQ(vk::choose_memory_type(igpu.mp, ~0u, vk::Placement::Shared), 1);
  EXPECT_EQ(vk::choose_memory_type(igpu.mp, ~0u, vk::Placement::Host), 1);
}

TEST(DeviceMemory, StagingOnDiscreteGpusUnlessAsked) {
  const char* saved = std::getenv("NRMF_VK_STAGING");
  const std::string keep = saved ? saved : "";
  unsetenv("NRMF_VK_STAGING");
  EXPECT_TRUE(vk::wants_staging(vk::Staging::Auto, "discrete"));
  EXPECT_FALSE(vk::wants_staging(vk::Staging::Auto, "integrated"));
  EXPECT_FALSE(vk::wants_staging(vk::Staging::Auto, "cpu"));
  EXPECT_TRUE(vk::wants_staging(vk::Staging::On, "cpu"));
  EXPECT_FALSE(vk::wants_staging(vk::Staging::Off, "discrete"));
  setenv("NRMF_VK_STAGING", "1", 1);
  EXPECT_TRUE(vk::wants_staging(vk::Staging::Auto, "cpu"));
  EXPECT_FALSE(vk::wants_staging(vk::Staging::Off, "cpu")) << "an explicit choice wins over the variable";
  setenv("NRMF_VK_STAGING", "0", 1);
  EXPECT_FALSE(vk::wants_staging(vk::Staging::Auto, "discrete"));
  if (saved)
    setenv("NRMF_VK_STAGING", keep.c_str(), 1);
  else
    unsetenv("NRMF_VK_STAGING");
}

TEST(DeviceMemory, WorkBytesRespectEveryLimit) {
  vk::DeviceInfo d;
  EXPECT_EQ(d.max_work_bytes(), UINT64_MAX) << "nothing queried, nothing limits";
  d.max_storage_buffer_range = 128u << 20;
  d.max_texel_elements = 4u << 20;  // 64 MB of RGBA32F texels
  d.max_allocation_bytes = 1ull << 32;
  d.device_local_bytes = 1ull << 34;
  EXPECT_EQ(d.max_work_bytes(), uint64_t(64) << 20);
  d.device_local_bytes = 128u << 20;
  EXPECT_EQ(d.max_work_bytes(), uint64_t(32) << 20) << "a quarter of local memory";
}
