// `nrmf bench`'s measurements (host/model/backend_bench): every cell runs or says why not, the
// ratios are to the fast CPU path, and parity catches a backend whose values or whose gradients
// alone are wrong.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "host/model/backend_bench.hpp"
#include "random_net.hpp"

using namespace nrmf;

namespace {

// The fast path with its answers bent: values scaled by (1 + value_error), each joint's gradient
// turned a little (its first element grows by gradient_error of the sample's gradient norm), and a
// wait of `delay_per_item` seconds per sample.
class Bent : public mlp::FieldEvaluator {
 public:
  Bent(const mlp::FieldNet& n, double value_error, double gradient_error, double delay_per_item = 0)
      : e_(mlp::make_fast_evaluator(n)), D_(n.spec.input_size()), v_(value_error), g_(gradient_error), delay_(delay_per_item) {}
  const char* name() const override { return "bent"; }
  void forward(const float* x, int batch, float* f) override {
    e_->forward(x, batch, f);
    bend(batch, f, nullptr);
  }
  void forward_grad(const float* x, int batch, float* f, float* dfdx) override {
    e_->forward_grad(x, batch, f, dfdx);
    bend(batch, f, dfdx);
  }
  void backward_params(const float* x, int batch, const float* dl_df, float* f, float* grad) override {
    e_->backward_params(x, batch, dl_df, f, grad);
  }

 private:
  void bend(int batch, float* f, float* dfdx) const {
    for (int i = 0; i < batch; ++i) f[i] *= float(1 + v_);
    if (dfdx)
      for (int i = 0; i < batch; ++i) {
        float* g = dfdx + size_t(i) * D_;
        double n2 = 0;
        for (size_t k = 0; k < D_; ++k) n2 += double(g[k]) * g[k];
        g[D_ - 3] += float(g_ * std::sqrt(n2));
      }
    if (delay_ > 0) std::this_thread::sleep_for(std::chrono::duration<double>(delay_ * batch));
  }
  std::unique_ptr<mlp::FieldEvaluator> e_;
  size_t D_;
  double v_, g_, delay_;
};

BenchOptions quick() {
  BenchOptions o;
  o.batches = {17, 1};  // out of order on purpose: cells run ascending
  o.min_seconds = 0;
  return o;
}

const BenchCell& cell(const BenchReport& r, const std::string& backend, BenchOp op, int batch) {
  for (const auto& c : r.cells)
    if (c.backend == backend && c.op == op && c.batch == batch) return c;
  throw std::runtime_error("no cell " + backend + " " + bench_op_name(op) + " " + std::to_string(batch));
}

}  // namespace

TEST(BackendBench, MeasuresEveryCellAgainstTheReference) {
  const mlp::FieldNet n = test::random_net(4, 3);
  const std::vector<BenchBackend> backends = {{"reference", "", [&] { return mlp::make_reference_evaluator(n); }},
                                              {"cpu", "", [&] { return mlp::make_fast_evaluator(n); }}};
  const BenchReport r = run_bench(n, backends, quick());
  ASSERT_EQ(r.cells.size(), 2u * 3 * 2);
  EXPECT_EQ(r.cells[0].batch, 1);
  EXPECT_TRUE(r.parity_ok);
  for (const auto& c : r.cells) {
    EXPECT_TRUE(c.skipped.empty()) << c.skipped;
    EXPECT_GE(c.calls, 1);
    EXPECT_GT(c.items_per_s, 0);
    EXPECT_EQ(c.parity_rows, c.batch);
    EXPECT_EQ(c.device_s, -1) << "no timestamps on the CPU";
    if (c.backend == "cpu") {
      EXPECT_EQ(c.ratio_to_cpu, 1.0);
      // float sums against double sums: near, not equal (an evaluator compared with itself would be 0).
      EXPECT_LT(c.parity, 1e-5) << bench_op_name(c.op);
    } else {
      // The reference against itself, row by row: the same numbers (the pose distance of equal
      // quaternions rounds to about 1e-16).
      EXPECT_LT(c.parity, 1e-12) << bench_op_name(c.op);
    }
  }
}

TEST(BackendBench, ParityCatchesWrongValuesAndWrongGradients) {
  const mlp::FieldNet n = test::random_net(7, 4);
  BenchOptions o = quick();
  o.kind = FieldKind::Velocity;
  const std::vector<BenchBackend> backends = {{"cpu", "", [&] { return mlp::make_fast_evaluator(n); }},
                                              {"values-off", "", [&] { return std::make_unique<Bent>(n, 1e-3, 0); }},
                                              {"gradients-off", "", [&] { return std::make_unique<Bent>(n, 0, 1e-2); }}};
  const BenchReport r = run_bench(n, backends, o);
  EXPECT_FALSE(r.parity_ok);
  for (int b : {1, 17}) {
    EXPECT_TRUE(cell(r, "cpu", BenchOp::Gradients, b).parity_ok);
    EXPECT_FALSE(cell(r, "values-off", BenchOp::Values, b).parity_ok);
    EXPECT_NEAR(cell(r, "values-off", BenchOp::Values, b).parity, 1e-3, 2e-5);
    EXPECT_TRUE(cell(r, "gradients-off", BenchOp::Values, b).parity_ok) << "its values are right";
    EXPECT_FALSE(cell(r, "gradients-off", BenchOp::Gradients, b).parity_ok);
    // The projection follows the turned gradient to another point of the level set.
    EXPECT_FALSE(cell(r, "gradients-off", BenchOp::Projection, b).parity_ok) << cell(r, "gradients-off", BenchOp::Projection, b).parity;
    EXPECT_TRUE(cell(r, "cpu", BenchOp::Projection, b).parity_ok) << cell(r, "cpu", BenchOp::Projection, b).parity;
  }
}

TEST(BackendBench, CellsPredictedOverTheBudgetAreLeftOutAndSaySo) {
  const mlp::FieldNet n = test::random_net(4, 5);
  BenchOptions o;
  o.batches = {1, 2, 200};
  o.ops = {BenchOp::Values};
  o.min_seconds = 0.01;
  o.cell_budget = 0.05;  // 1 ms a sample: 200 samples would take 0.2 s
  const std::vector<BenchBackend> backends = {{"cpu", "", [&] { return mlp::make_fast_evaluator(n); }},
                                              {"slow", "", [&] { return std::make_unique<Bent>(n, 0, 0, 1e-3); }}};
  const BenchReport r = run_bench(n, backends, o);
  EXPECT_TRUE(cell(r, "slow", BenchOp::Values, 2).skipped.empty());
  const BenchCell& big = cell(r, "slow", BenchOp::Values, 200);
  EXPECT_NE(big.skipped.find("over the cell budget"), std::string::npos) << big.skipped;
  EXPECT_EQ(big.calls, 0);
  EXPECT_TRUE(cell(r, "cpu", BenchOp::Values, 200).skipped.empty());
  EXPECT_LT(cell(r, "slow", BenchOp::Values, 2).ratio_to_cpu, 1.0);
  EXPECT_TRUE(r.parity_ok) << "a skipped cell is no parity failure";
}

TEST(BackendBench, TheTrajectoryFieldHasNoProjection) {
  const mlp::FieldNet n = test::random_trajectory_net(5, 6);
  BenchOptions o = quick();
  o.projectable = false;
  const BenchReport r = run_bench(n, {{"cpu", "", [&] { return mlp::make_fast_evaluator(n); }}}, o);
  ASSERT_EQ(r.cells.size(), 4u);
  for (const auto& c : r.cells) EXPECT_NE(c.op, BenchOp::Projection);
  EXPECT_TRUE(r.parity_ok);
}
