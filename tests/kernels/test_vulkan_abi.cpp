// The Vulkan backend's host side without a device: every shader's push-constant
// block matches its C++ struct member for member, and the device layout puts each weight, its
// transpose, each bias and the encoder table where the shaders read them.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <regex>
#include <sstream>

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
