// The Vulkan backend on the available device (lavapipe in CI) beyond the parity sweep of
// tests/kernels/test_parity.cpp: the loop-limit guard batch (>= 65536), the device projection
// loops, tasks on the device, device selection errors and a device whose subgroups are too narrow.
// Validation is on and any validation error fails.
// No device: a failure in CI (CI set), a visible skip elsewhere.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <random>

#include <sys/wait.h>

#include "host/io/text_file.hpp"
#include "host/motion/synthetic.hpp"
#include "host/tto/denoise.hpp"
#include "kernels/error.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "host/model/backend.hpp"
#include "kernels/projection/rmf_grad.hpp"
#include "random_net.hpp"
#include "kernels/vulkan/evaluator_vulkan.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

constexpr int J = kModelledJoints;

class VulkanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    try {
      vk::ContextOptions o;
      o.validation = true;
      o.quiet = true;
      ctx_ = std::make_unique<vk::Context>(o);
    } catch (const Error& e) {
      if (std::getenv("CI")) FAIL() << "no Vulkan device opened in CI: " << e.what();
      GTEST_SKIP() << "no Vulkan device: " << e.what();
    }
  }
  void TearDown() override {
    if (ctx_) {
      EXPECT_EQ(ctx_->validation_errors(), 0) << "validation errors were reported";
    }
  }
  std::unique_ptr<vk::Context> ctx_;
};

mlp::FieldNet random_net(int in_dim, uint64_t seed) { return test::random_net(in_dim, seed); }
std::vector<float> quaternion_inputs(const mlp::FieldNet& n, int batch, uint64_t seed) { return test::field_inputs(n, batch, seed); }

// Values within `vt` relative (floor 1e-3), gradients within `gt` of each sample's gradient norm
// per element and gt/10 on average.
void expect_parity(const std::vector<float>& f, const std::vector<float>& fr, const std::vector<float>& g, const std::vector<float>& gr,
                   int D, double vt, double gt, const std::string& what) {
  double worst_v = 0, worst_g = 0, mean_g = 0;
  const size_t n = f.size();
  for (size_t i = 0; i < n; ++i) {
    worst_v = std::max(worst_v, std::abs(f[i] - fr[i]) / std::max(1e-3, double(std::abs(fr[i]))));
    double r2 = 0;
    for (int k = 0; k < D; ++k) r2 += double(gr[i * D + k]) * gr[i * D + k];
    const double scale = std::max(std::sqrt(r2), 1e-6);
    double sum = 0;
    for (int k = 0; k < D; ++k) {
      const double e = std::abs(g[i * D + k] - gr[i * D + k]) / scale;
      worst_g = std::max(worst_g, e);
      sum += e;
    }
    mean_g += sum / D;
  }
  EXPECT_LT(worst_v, vt) << what;
  EXPECT_LT(worst_g, gt) << what;
  EXPECT_LT(mean_g / double(n), gt / 10) << what;
}

}  // namespace

TEST_F(VulkanTest, ListsTheDevice) {
  const auto devs = vk::list_devices();
  ASSERT_FALSE(devs.empty());
  EXPECT_FALSE(ctx_->device_info().name.empty());
  EXPECT_GE(VK_API_VERSION_MINOR(ctx_->device_info().api_version), 1u);
}

TEST_F(VulkanTest, BadSelectionsAreClearErrors) {
  vk::ContextOptions o;
  o.device = "99";
  try {
    vk::Context c(o);
    FAIL() << "index 99 opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("found:"), std::string::npos) << e.what();
  }
  o.device = "no-such-gpu";
  EXPECT_THROW(vk::Context c(o), Error);
}

// The layer shaders need subgroup shuffles over at least 8 lanes; lavapipe at 128 bits has 4.
// A command on such a device says so in one error line and writes nothing.
TEST_F(VulkanTest, NarrowSubgroupsAreAClearError) {
  if (ctx_->device_info().name.find("llvmpipe") == std::string::npos) GTEST_SKIP() << "needs lavapipe to narrow its subgroups";
  const std::string in = std::string(NRMF_SOURCE_DIR) + "/../shared/data/cmu/07_05.bvh";
  if (!std::filesystem::exists(in)) {
    if (std::getenv("CI")) FAIL() << "missing " << in;
    GTEST_SKIP() << "no data at " << in;
  }
  const auto dir = std::filesystem::temp_directory_path() / "nrmf_vk_narrow";
  std::filesystem::create_directories(dir);
  const auto out = dir / "scores.csv", err = dir / "stderr", listing = dir / "info";
  std::filesystem::remove(out);
  // Only where this lavapipe honours the narrower vector width (its name then says 128 bits).
  ASSERT_EQ(std::system(("LP_NATIVE_VECTOR_WIDTH=128 " + std::string(NRMF_BINARY) + " info >" + listing.string() + " 2>&1").c_str()), 0);
  if (io::read_file(listing.string()).find("128 bits") == std::string::npos)
    GTEST_SKIP() << "this lavapipe ignores LP_NATIVE_VECTOR_WIDTH=128";
  const std::string cmd = "LP_NATIVE_VECTOR_WIDTH=128 " + std::string(NRMF_BINARY) + " score --backend vulkan --in " + in + " --out " +
                          out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string text = io::read_file(err.string());
  EXPECT_NE(text.find("nrmf: error: vulkan: "), std::string::npos) << text;
  EXPECT_NE(text.find("lacks compute subgroup shuffles over at least 8 lanes (has 4)"), std::string::npos) << text;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(VulkanTest, LargeBatchGuardsTheLoopLimit) {
  // 65 600 samples: several submissions, every invocation's loops far below lavapipe's limit.
  const mlp::FieldNet n = random_net(4, 3);
  const int batch = 65600, D = n.spec.input_size();
  const auto x = quaternion_inputs(n, batch, 9);
  std::vector<float> f(batch), g(size_t(batch) * D), fc(batch), gc(size_t(batch) * D);
  vk::VulkanFieldEvaluator vke(n, *ctx_, FieldKind::Pose);
  vke.forward_grad(x.data(), batch, f.data(), g.data());
  mlp::make_fast_evaluator(n)->forward_grad(x.data(), batch, fc.data(), gc.data());
  expect_parity(f, fc, g, gc, D, 1e-4, 1e-3, "batch 65600 vs fast");
  // A sample of the rows against the reference oracle as well.
  std::vector<float> xs, fs, gs;
  for (int i = 0; i < batch; i += 641) {
    xs.insert(xs.end(), x.begin() + long(i) * D, x.begin() + long(i + 1) * D);
    fs.push_back(f[i]);
    gs.insert(gs.end(), g.begin() + long(i) * D, g.begin() + long(i + 1) * D);
  }
  const int m = int(fs.size());
  std::vector<float> fr(m), gr(size_t(m) * D);
  mlp::make_reference_evaluator(n)->forward_grad(xs.data(), m, fr.data(), gr.data());
  expect_parity(fs, fr, gs, gr, D, 1e-4, 1e-3, "batch 65600 sample vs reference");
}

// alpha 400 (steps near 1 rad at this network's f of about 0.003) overshoots, so samples stop on a step that raised f and both loops must
// undo it.
TEST_F(VulkanTest, DeviceProjectionEndsWhereTheCpuDoes) {
  const mlp::FieldNet n = random_net(4, 21);
  const int batch = 100;
  for (double alpha : {1.0, 400.0}) {
    auto x = quaternion_inputs(n, batch, 5);
    std::vector<Quatd> theta(size_t(batch) * J);
    for (size_t i = 0; i < theta.size(); ++i) theta[i] = {x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]};
    ProjectionOptions o;
    o.max_iterations = 10;
    o.tolerance = 1e-4;
    o.alpha = alpha;
    auto cpu = mlp::make_fast_evaluator(n);
    const auto rc = project_poses(*cpu, theta.data(), batch, o);
    vk::VulkanFieldEvaluator vke(n, *ctx_, FieldKind::Pose);
    const auto rv = vke.project(x.data(), batch, o);
    double worst = 0;
    int stopped_early = 0;
    for (int i = 0; i < batch; ++i) {
      std::vector<Quatd> q(J);
      for (int j = 0; j < J; ++j) {
        const float* p = &x[(size_t(i) * J + j) * 4];
        q[j] = {p[0], p[1], p[2], p[3]};
      }
      worst = std::max(worst, so3::pose_distance(q.data(), &theta[size_t(i) * J], J));
      EXPECT_EQ(rv[i].iterations, rc[i].iterations) << "alpha " << alpha << " sample " << i;
      EXPECT_NEAR(rv[i].f_initial, rc[i].f_initial, 1e-4 * std::max(1.0, rc[i].f_initial));
      EXPECT_NEAR(rv[i].f_final, rc[i].f_final, 1e-3);
      EXPECT_LE(rv[i].f_final, rv[i].f_initial) << "alpha " << alpha << " sample " << i;
      stopped_early += rc[i].iterations < o.max_iterations && !rc[i].converged;
    }
    EXPECT_LT(worst, 1e-3) << "alpha " << alpha;
    if (alpha > 1) {
      EXPECT_GT(stopped_early, 0) << "no sample stopped on a raising step: the undo is not exercised";
    }
  }
}

// motion_step.comp: velocity and acceleration projection on the device, through the evaluator
// interface (FieldEvaluator::project_motion), against the CPU loop on the same network.
TEST_F(VulkanTest, DeviceMotionProjectionEndsWhereTheCpuDoes) {
  for (FieldKind kind : {FieldKind::Velocity, FieldKind::Acceleration}) {
    const mlp::FieldNet n = random_net(field_in_dim(kind), 31 + int(kind));
    const int batch = 64;
    const double fps = 30.0;
    std::mt19937 rng(8);
    std::normal_distribution<double> g(0, 1);
    std::vector<Quatd> theta(size_t(batch) * J);
    std::vector<Vector3d> omega(theta.size()), v0(theta.size());
    for (auto& q : theta) q = so3::canonical_hemisphere(so3::exp_quat(Vector3d(0.3 * g(rng), 0.3 * g(rng), 0.3 * g(rng))));
    for (auto& w : omega) w = Vector3d(g(rng), g(rng), g(rng)) * 2.0;
    for (auto& a : v0) a = Vector3d(g(rng), g(rng), g(rng)) * (kind == FieldKind::Velocity ? 2.0 : 20.0);
    ProjectionOptions o;
    o.max_iterations = 6;
    o.tolerance = 1e-5;
    const Vector3d* cond = kind == FieldKind::Velocity ? nullptr : omega.data();
    auto cpu = mlp::make_fast_evaluator(n);
    auto vc = v0, vd = v0;
    const auto rc = project_motion(*cpu, kind, theta.data(), cond, vc.data(), batch, fps, o);
    auto dev = vk::make_vulkan_evaluator(n, *ctx_, kind);
    const auto rd = project_motion(*dev, kind, theta.data(), cond, vd.data(), batch, fps, o);
    double worst = 0, moved = 0;
    for (size_t i = 0; i < vc.size(); ++i) worst = std::max(worst, (vc[i] - vd[i]).norm()), moved = std::max(moved, (vc[i] - v0[i]).norm());
    // The device holds the moving components in float feature units (v / fps^k); a few ulps of
    // each of 6 Newton steps, scaled back by fps^k.
    EXPECT_GT(moved, 1e-3) << field_name(kind) << ": the projection must move something for the comparison to mean anything";
    EXPECT_LT(worst, 1e-3 * std::max(1.0, moved)) << field_name(kind);
    for (int i = 0; i < batch; ++i) {
      EXPECT_EQ(rd[i].iterations, rc[i].iterations) << field_name(kind) << " sample " << i;
      EXPECT_NEAR(rd[i].f_final, rc[i].f_final, 1e-4 * std::max(1.0, rc[i].f_initial));
    }
    // The pose field's evaluator cannot project a velocity, and a velocity evaluator no pose.
    EXPECT_THROW(project_motion(*dev, kind == FieldKind::Velocity ? FieldKind::Acceleration : FieldKind::Velocity, theta.data(),
                                omega.data(), vd.data(), batch, fps, o),
                 Error);
    EXPECT_THROW(project_poses(*dev, theta.data(), batch, o), Error);
  }
}

// Device-local buffers behind staging copies (what a discrete GPU gets) run the same shaders on
// the same numbers as mapped memory: values, gradients and projections agree bit for bit, a net
// that changes between calls is followed, and the timestamps split the copies from the dispatches.
TEST_F(VulkanTest, StagedBuffersGiveTheMappedResults) {
  vk::ContextOptions so, mo;
  so.validation = mo.validation = true;
  so.quiet = mo.quiet = true;
  so.staging = vk::Staging::On;
  mo.staging = vk::Staging::Off;
  vk::Context staged_ctx(so), mapped_ctx(mo);
  ASSERT_TRUE(staged_ctx.staging());
  ASSERT_FALSE(mapped_ctx.staging());
  mlp::FieldNet n = random_net(4, 41);
  const int batch = 5000, D = n.spec.input_size();  // two submissions at the mapped capacity
  const auto x = quaternion_inputs(n, batch, 12);
  vk::VulkanFieldEvaluator staged(n, staged_ctx, FieldKind::Pose), mapped(n, mapped_ctx, FieldKind::Pose);
  EXPECT_TRUE(staged.staged());
  EXPECT_FALSE(mapped.staged());
  for (int round = 0; round < 2; ++round) {
    std::vector<float> fs(batch), gs(size_t(batch) * D), fm(batch), gm(size_t(batch) * D);
    staged.forward_grad(x.data(), batch, fs.data(), gs.data());
    mapped.forward_grad(x.data(), batch, fm.data(), gm.data());
    EXPECT_EQ(fs, fm) << "round " << round;
    EXPECT_EQ(gs, gm) << "round " << round;
    if (round == 1) {
      std::vector<float> fc(batch), gc(size_t(batch) * D);
      mlp::make_fast_evaluator(n)->forward_grad(x.data(), batch, fc.data(), gc.data());
      expect_parity(fs, fc, gs, gc, D, 1e-4, 1e-3, "staged, after the net changed");
    }
    if (staged_ctx.timestamps_supported()) {
      EXPECT_GT(staged.compute_seconds(), 0.0);
      EXPECT_GE(staged.device_seconds(), staged.compute_seconds());
    }
    // The evaluators read the net at every call: the second round sees other weights.
    for (size_t i = 0; i < n.params.size(); i += 3) n.params[i] *= -1.0f;
    n.input_scale[0] *= 2.0f;
  }
  auto xs = x, xm = x;
  ProjectionOptions o;
  o.max_iterations = 9;  // rounds of 4 and a last one of 2
  o.tolerance = 1e-5;
  const auto rs = staged.project(xs.data(), 300, o), rm = mapped.project(xm.data(), 300, o);
  EXPECT_EQ(xs, xm);
  for (int i = 0; i < 300; ++i) {
    EXPECT_EQ(rs[i].iterations, rm[i].iterations) << i;
    EXPECT_EQ(rs[i].f_initial, rm[i].f_initial) << i;
    EXPECT_EQ(rs[i].f_final, rm[i].f_final) << i;
  }
  EXPECT_NE(xs, x) << "the projection must move the poses for the comparison to mean anything";
  EXPECT_EQ(staged_ctx.validation_errors(), 0);
  EXPECT_EQ(mapped_ctx.validation_errors(), 0);
}

TEST_F(VulkanTest, TrainingIsRefused) {
  const mlp::FieldNet n = random_net(4, 1);
  vk::VulkanFieldEvaluator vke(n, *ctx_, FieldKind::Pose);
  std::vector<float> x(size_t(n.spec.input_size())), f(1), seed(1, 1.0f), g(n.param_count());
  EXPECT_THROW(vke.backward_params(x.data(), 1, seed.data(), f.data(), g.data()), Error);
}

TEST_F(VulkanTest, TasksRunOnTheDeviceLikeOnTheCpu) {
  // Denoising with every field evaluation on the device ends where the CPU run does.
  const std::string path = std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5";
  const Model model = load_model(path);
  const Motion m = synthetic_walk(30);
  std::vector<Vector3d> y = m.joint_positions();
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 0.04);
  for (auto& p : y) p += Vector3d(n(rng), n(rng), n(rng));
  tto::DenoiseOptions o;
  o.stage1_iterations = o.stage2_iterations = 30;
  const FieldSet dev =
      make_field_set(model, [&](const mlp::FieldNet& net, FieldKind k) { return vk::make_vulkan_evaluator(net, *ctx_, k); });
  const auto a = tto::denoise(model, cpu_field_set(model), y, m.frames, o);
  const auto b = tto::denoise(model, dev, y, m.frames, o);
  double worst = 0;
  for (size_t i = 0; i < a.joints.size(); ++i) worst = std::max(worst, (a.joints[i] - b.joints[i]).norm());
  EXPECT_LT(worst, 5e-3) << "max joint difference cpu vs vulkan (m)";
  EXPECT_NEAR(a.energy_final, b.energy_final, 1e-3 * std::abs(a.energy_final));
}
