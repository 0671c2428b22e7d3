// One parity sweep (ncnn-style): every field backend - the reference, the Eigen
// path, the register-tiled fast path and Vulkan - against the double-precision oracle
// reference_value, over the three fields' input sizes and batches that straddle every tile and
// chunk boundary. Each tolerance says what it allows for.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <tuple>

#include "random_net.hpp"
#include "kernels/error.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/vulkan/evaluator_vulkan.hpp"

using namespace nrmf;

namespace {

enum class Backend { Reference, Eigen, Tiled, Vulkan, VulkanStaged };

const char* backend_name(Backend b) {
  static const char* n[] = {"Reference", "Eigen", "Tiled", "Vulkan", "VulkanStaged"};
  return n[int(b)];
}

struct Tolerance {
  double value;     // |f - f*| / max(|f*|, 1e-3)
  double gradient;  // per element, relative to the sample's gradient norm; a tenth of it on average
};

Tolerance tolerance(Backend b) {
  switch (b) {
    // Double accumulation; only the float output and the float input normalisation round.
    case Backend::Reference:
      return {1e-6, 1e-6};
    // float32 sums of up to 256 products per layer over five layers: about 1e-6 relative, with a
    // tenfold margin; single gradient elements that nearly cancel get 1e-4 of the norm.
    case Backend::Eigen:
    case Backend::Tiled:
      return {1e-5, 1e-4};
    // lavapipe neither fuses multiply-adds nor orders sums as the CPU does, and its Softplus goes
    // through its own exp/log: about 1e-5 relative, with a tenfold margin.
    case Backend::Vulkan:
    case Backend::VulkanStaged:
      return {1e-4, 1e-3};
  }
  return {0, 0};
}

// One Vulkan context per memory placement for the whole sweep (opening one costs about 0.2 s),
// validation on: mapped memory, and device-local buffers behind staging copies as on a discrete GPU.
// They close before the program exits: at exit lavapipe's LLVM may already be gone.
std::unique_ptr<vk::Context> sweep_contexts[2];

class CloseContexts : public ::testing::Environment {
 public:
  void TearDown() override {
    for (auto& c : sweep_contexts) c.reset();
  }
};
[[maybe_unused]] ::testing::Environment* const close_contexts = ::testing::AddGlobalTestEnvironment(new CloseContexts);

vk::Context* vulkan_context(bool staged, std::string& why) {
  static std::string error[2];
  static bool tried[2] = {false, false};
  if (!tried[staged]) {
    tried[staged] = true;
    try {
      vk::ContextOptions o;
      o.validation = true;
      o.quiet = true;
      o.staging = staged ? vk::Staging::On : vk::Staging::Off;
      sweep_contexts[staged] = std::make_unique<vk::Context>(o);
    } catch (const Error& e) {
      error[staged] = e.what();
    }
  }
  why = error[staged];
  return sweep_contexts[staged].get();
}

struct Oracle {
  std::vector<float> x;
  std::vector<double> f, g;
};

// The oracle's values and input gradients, computed once per (input size, batch).
const Oracle& oracle(const mlp::FieldNet& n, int in_dim, int batch) {
  static std::map<std::pair<int, int>, Oracle> cache;
  auto it = cache.find({in_dim, batch});
  if (it != cache.end()) return it->second;
  Oracle o;
  o.x = test::field_inputs(n, batch, 100 + uint64_t(batch));
  const int D = n.spec.input_size();
  const std::vector<double> p(n.params.begin(), n.params.end());
  o.f.resize(size_t(batch));
  o.g.resize(size_t(batch) * D);
  std::vector<double> xi(static_cast<size_t>(D));
  for (int i = 0; i < batch; ++i) {
    for (int k = 0; k < D; ++k) xi[size_t(k)] = o.x[size_t(i) * D + k];
    o.f[size_t(i)] = mlp::reference_value(n, p.data(), xi.data(), &o.g[size_t(i) * D], nullptr);
  }
  return cache.emplace(std::make_pair(in_dim, batch), std::move(o)).first->second;
}

const mlp::FieldNet& net(int in_dim) {
  static std::map<int, mlp::FieldNet> nets;
  auto it = nets.find(in_dim);
  // Past the three fields' sizes: the trajectory field's network over windows of in_dim / 3 frames.
  if (it == nets.end())
    it = nets.emplace(in_dim, in_dim > 10 ? test::random_trajectory_net(in_dim / 3, 11 + uint64_t(in_dim))
                                          : test::random_net(in_dim, 11 + uint64_t(in_dim)))
             .first;
  return it->second;
}

using Param = std::tuple<Backend, int, int>;  // backend, per-joint input size, batch

std::string parity_name(const ::testing::TestParamInfo<Param>& p) {
  return std::string(backend_name(std::get<0>(p.param))) + "_in" + std::to_string(std::get<1>(p.param)) + "_batch" +
         std::to_string(std::get<2>(p.param));
}

class Parity : public ::testing::TestWithParam<Param> {};

}  // namespace

TEST_P(Parity, ValuesAndInputGradientsMatchTheOracle) {
  const auto [backend, in_dim, batch] = GetParam();
  const mlp::FieldNet& n = net(in_dim);
  std::unique_ptr<mlp::FieldEvaluator> e;
  vk::Context* ctx = nullptr;
  switch (backend) {
    case Backend::Reference:
      e = mlp::make_reference_evaluator(n);
      break;
    case Backend::Eigen:
      e = mlp::make_eigen_evaluator(n);
      break;
    case Backend::Tiled:
      e = mlp::make_fast_evaluator(n);
      break;
    case Backend::Vulkan:
    case Backend::VulkanStaged: {
      std::string why;
      ctx = vulkan_context(backend == Backend::VulkanStaged, why);
      if (!ctx) {
        if (std::getenv("CI")) FAIL() << "no Vulkan device opened in CI: " << why;
        GTEST_SKIP() << "no Vulkan device: " << why;
      }
      e = vk::make_vulkan_evaluator(n, *ctx, in_dim > 10 ? FieldKind::Pose : FieldKind((in_dim - 4) / 3));
      break;
    }
  }
  const Oracle& o = oracle(n, in_dim, batch);
  const int D = n.spec.input_size();
  std::vector<float> f(static_cast<size_t>(batch)), g(static_cast<size_t>(batch) * D), f_only(static_cast<size_t>(batch));
  e->forward_grad(o.x.data(), batch, f.data(), g.data());
  e->forward(o.x.data(), batch, f_only.data());
  const Tolerance tol = tolerance(backend);
  double worst_v = 0, worst_g = 0, mean_g = 0;
  for (int i = 0; i < batch; ++i) {
    worst_v = std::max(worst_v, std::abs(f[size_t(i)] - o.f[size_t(i)]) / std::max(1e-3, std::abs(o.f[size_t(i)])));
    double r2 = 0;
    for (int k = 0; k < D; ++k) r2 += o.g[size_t(i) * D + k] * o.g[size_t(i) * D + k];
    const double scale = std::max(std::sqrt(r2), 1e-6);
    double sum = 0;
    for (int k = 0; k < D; ++k) {
      const double err = std::abs(g[size_t(i) * D + k] - o.g[size_t(i) * D + k]) / scale;
      worst_g = std::max(worst_g, err);
      sum += err;
    }
    mean_g += sum / D;
    // The value pass alone is the same computation as the first half of forward_grad.
    EXPECT_EQ(f_only[size_t(i)], f[size_t(i)]) << "sample " << i;
  }
  EXPECT_LT(worst_v, tol.value);
  EXPECT_LT(worst_g, tol.gradient);
  EXPECT_LT(mean_g / batch, tol.gradient / 10);
  if (ctx) {
    EXPECT_EQ(ctx->validation_errors(), 0) << "validation errors were reported";
  }
}

// Batches: 1 and 3 (the tiled path's one-sample products), 4 (and training's hand-over to Eigen), 5, 16/17 (one AVX-512
// vector), 47-49 (the 48-sample chunk), 63/64 (a Vulkan workgroup), 1000 (several chunks and
// threads). Input sizes: pose 4, velocity 7, acceleration 10 per joint; 63, the trajectory
// field's 21 frames x 3 coordinates per joint (22 joints, wider encoders).
INSTANTIATE_TEST_SUITE_P(Sweep, Parity,
                         ::testing::Combine(::testing::Values(Backend::Reference, Backend::Eigen, Backend::Tiled, Backend::Vulkan),
                                            ::testing::Values(4, 7, 10, 63),
                                            ::testing::Values(1, 3, 4, 5, 16, 17, 47, 48, 49, 63, 64, 1000)),
                         parity_name);
// The staged copies on the batches that cross a workgroup and a submission's chunks.
INSTANTIATE_TEST_SUITE_P(Staged, Parity,
                         ::testing::Combine(::testing::Values(Backend::VulkanStaged), ::testing::Values(4, 7, 10, 63),
                                            ::testing::Values(1, 63, 1000)),
                         parity_name);
