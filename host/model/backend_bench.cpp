// The measurements of `nrmf bench` (backend_bench.hpp). Parity: values as |f - f_ref| /
// max(|f_ref|, 1e-3), gradients as |g - g_ref| / |g_ref| per sample (norms over the sample's
// inputs), projections as |f_final - f_final_ref| / max(f_initial_ref, 1e-3): the largest over the
// rows compared, at most 512 rows spread over the batch; projections as where each sample ends,
// d(x, x_ref) / d(x_0, x_ref) (geodesic pose distance, or the velocity's or acceleration's norm):
// how far from the reference's end point, as a share of the way the reference moved it, on 64 rows
// (the reference's loop is the slowest thing measured). The projection is fixed_projection below.
#include "host/model/backend_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <random>

#include "kernels/projection/rmf_grad.hpp"
#include "kernels/so3/so3.hpp"
#include "kernels/vulkan/evaluator_vulkan.hpp"

namespace nrmf {

const char* bench_op_name(BenchOp op) {
  static const char* n[] = {"values", "gradients", "projection"};
  return n[int(op)];
}

namespace {

constexpr int J = kModelledJoints;
constexpr double kFps = 30.0;

// One batch's inputs: states (for the projections) and their feature rows.
struct Inputs {
  std::vector<Quatd> theta;
  std::vector<Eigen::Vector3d> omega, acc;
  std::vector<float> x;
};

Inputs make_inputs(const mlp::FieldNet& net, const BenchOptions& o, int batch) {
  std::mt19937_64 rng(o.seed * 1000003 + uint64_t(batch));
  std::normal_distribution<double> g(0, 1);
  Inputs in;
  const int D = net.spec.input_size();
  in.x.resize(size_t(batch) * D);
  if (!o.projectable) {
    // Windows of joint positions: a body's scale, about 30 cm around the window's centre.
    for (float& v : in.x) v = float(0.3 * g(rng));
    return in;
  }
  const size_t n = size_t(batch) * J;
  in.theta.resize(n), in.omega.resize(n), in.acc.resize(n);
  for (size_t i = 0; i < n; ++i) {
    in.theta[i] = so3::canonical_hemisphere(so3::exp_quat(Eigen::Vector3d(Eigen::Vector3d(g(rng), g(rng), g(rng)) * 0.5)));
    in.omega[i] = Eigen::Vector3d(g(rng), g(rng), g(rng)) * 2.0;
    in.acc[i] = Eigen::Vector3d(g(rng), g(rng), g(rng)) * 20.0;
  }
  for (int b = 0; b < batch; ++b) {
    const size_t r = size_t(b) * J;
    field_features(o.kind, &in.theta[r], &in.omega[r], &in.acc[r], kFps, &in.x[size_t(b) * D]);
  }
  return in;
}

std::vector<int> parity_rows(int batch, int most) {
  std::vector<int> rows;
  for (int i = 0; i < std::min(batch, most); ++i) rows.push_back(int(int64_t(i) * batch / std::min(batch, most)));
  return rows;
}

// What one call computes, on the whole batch; only the parity rows are kept.
struct Outcome {
  std::vector<float> f, g;
  std::vector<Quatd> theta;        // projected poses, J per row
  std::vector<Eigen::Vector3d> v;  // projected velocities or accelerations, J per row
};

struct Call {
  double seconds = 0, device = -1, compute = -1;
};

// The projection every backend runs: the default step, at most 10 iterations, no tolerance, each
// sample stopping where f stops falling (that step undone). The default tolerance would stop a
// sample an iteration earlier on one backend than on the reference when rounding puts f on the
// other side of it; 30 iterations reach the fields' floor, where a Newton step of f / |grad f|^2
// with a vanishing gradient lands anywhere (measured: end points 1e-4 to 3e-1 of the way apart on
// every float path), and that is no parity error. Ten measure below 1e-4 on the shipped fields.
ProjectionOptions fixed_projection() {
  ProjectionOptions po;
  po.tolerance = 0;
  po.min_decrease = 0;
  po.max_iterations = 10;
  return po;
}

Call call(mlp::FieldEvaluator& e, const mlp::FieldNet& net, const BenchOptions& o, BenchOp op, const Inputs& in, int batch, Outcome* keep,
          const std::vector<int>& rows) {
  const int D = net.spec.input_size();
  std::vector<float> f(batch), g(op == BenchOp::Gradients ? size_t(batch) * D : 0);
  std::vector<Quatd> theta;
  std::vector<Eigen::Vector3d> v;
  if (op == BenchOp::Projection) {
    if (o.kind == FieldKind::Pose)
      theta = in.theta;
    else
      v = o.kind == FieldKind::Velocity ? in.omega : in.acc;
  }
  const auto t0 = std::chrono::steady_clock::now();
  switch (op) {
    case BenchOp::Values:
      e.forward(in.x.data(), batch, f.data());
      break;
    case BenchOp::Gradients:
      e.forward_grad(in.x.data(), batch, f.data(), g.data());
      break;
    case BenchOp::Projection:
      if (o.kind == FieldKind::Pose)
        project_poses(e, theta.data(), batch, fixed_projection());
      else
        project_motion(e, o.kind, in.theta.data(), o.kind == FieldKind::Velocity ? nullptr : in.omega.data(), v.data(), batch, kFps,
                       fixed_projection());
      break;
  }
  Call c;
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (const auto* vk = dynamic_cast<const vk::VulkanFieldEvaluator*>(&e))
    c.device = vk->device_seconds(), c.compute = vk->compute_seconds();
  if (keep) {
    for (int r : rows) {
      if (op == BenchOp::Projection) {
        if (o.kind == FieldKind::Pose)
          keep->theta.insert(keep->theta.end(), theta.begin() + int64_t(r) * J, theta.begin() + int64_t(r + 1) * J);
        else
          keep->v.insert(keep->v.end(), v.begin() + int64_t(r) * J, v.begin() + int64_t(r + 1) * J);
        continue;
      }
      keep->f.push_back(f[size_t(r)]);
      if (op == BenchOp::Gradients) keep->g.insert(keep->g.end(), g.begin() + int64_t(r) * D, g.begin() + int64_t(r + 1) * D);
    }
  }
  return c;
}

// The reference's answer on the parity rows alone (the rows of a batch are independent).
Outcome reference_outcome(const mlp::FieldNet& net, const BenchOptions& o, BenchOp op, const Inputs& in, const std::vector<int>& rows) {
  Inputs sub;
  const int D = net.spec.input_size();
  for (int r : rows) {
    sub.x.insert(sub.x.end(), in.x.begin() + int64_t(r) * D, in.x.begin() + int64_t(r + 1) * D);
    if (!in.theta.empty()) {
      sub.theta.insert(sub.theta.end(), in.theta.begin() + int64_t(r) * J, in.theta.begin() + int64_t(r + 1) * J);
      sub.omega.insert(sub.omega.end(), in.omega.begin() + int64_t(r) * J, in.omega.begin() + int64_t(r + 1) * J);
      sub.acc.insert(sub.acc.end(), in.acc.begin() + int64_t(r) * J, in.acc.begin() + int64_t(r + 1) * J);
    }
  }
  std::vector<int> all(rows.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = int(i);
  Outcome out;
  auto ref = mlp::make_reference_evaluator(net);
  call(*ref, net, o, op, sub, int(rows.size()), &out, all);
  return out;
}

double motion_distance(const Eigen::Vector3d* a, const Eigen::Vector3d* b) {
  double s = 0;
  for (int j = 0; j < J; ++j) s += (a[j] - b[j]).squaredNorm();
  return std::sqrt(s);
}

double parity(BenchOp op, const Outcome& got, const Outcome& ref, int D, const BenchOptions& o, const Inputs& in,
              const std::vector<int>& rows) {
  double worst = 0;
  if (op == BenchOp::Projection) {
    for (size_t i = 0; i < rows.size(); ++i) {
      const size_t at = i * J, from = size_t(rows[i]) * J;
      double off, moved;
      if (o.kind == FieldKind::Pose) {
        off = so3::pose_distance(&got.theta[at], &ref.theta[at], J);
        moved = so3::pose_distance(&in.theta[from], &ref.theta[at], J);
      } else {
        const auto& start = o.kind == FieldKind::Velocity ? in.omega : in.acc;
        off = motion_distance(&got.v[at], &ref.v[at]);
        moved = motion_distance(&start[from], &ref.v[at]);
      }
      worst = std::max(worst, off / std::max(moved, 1e-9));
    }
    return worst;
  }
  for (size_t i = 0; i < ref.f.size(); ++i) {
    worst = std::max(worst, std::abs(double(got.f[i]) - ref.f[i]) / std::max(std::abs(double(ref.f[i])), 1e-3));
    if (op != BenchOp::Gradients) continue;
    double d2 = 0, r2 = 0;
    for (int k = 0; k < D; ++k) {
      const double a = got.g[i * D + k], b = ref.g[i * D + k];
      d2 += (a - b) * (a - b), r2 += b * b;
    }
    worst = std::max(worst, std::sqrt(d2) / std::max(std::sqrt(r2), 1e-6));
  }
  return worst;
}

}  // namespace

BenchReport run_bench(const mlp::FieldNet& net, const std::vector<BenchBackend>& backends, const BenchOptions& o,
                      const std::function<void(int, int)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<BenchOp> ops;
  for (BenchOp op : o.ops)
    if (op != BenchOp::Projection || o.projectable) ops.push_back(op);
  std::vector<int> batches = o.batches;
  std::sort(batches.begin(), batches.end());
  std::map<int, Inputs> inputs;
  std::map<std::pair<int, int>, Outcome> references;  // (op, batch)
  for (int b : batches) inputs.emplace(b, make_inputs(net, o, b));
  BenchReport rep;
  const int total = int(backends.size() * ops.size() * batches.size());
  int done = 0;
  const int D = net.spec.input_size();
  for (const BenchBackend& be : backends) {
    std::unique_ptr<mlp::FieldEvaluator> e = be.make();
    for (BenchOp op : ops) {
      // A call's time as a fixed cost plus a cost per item, through the last two batches measured
      // (the smallest batches cost mostly the fixed part).
      std::vector<std::pair<int, double>> seen;
      auto predict = [&](int batch) {
        if (seen.empty()) return 0.0;
        if (seen.size() == 1) return seen[0].second * (seen[0].first > 1 ? double(batch) / seen[0].first : 1.0);
        const auto [b1, t1] = seen[seen.size() - 2];
        const auto [b2, t2] = seen.back();
        const double slope = std::max(0.0, (t2 - t1) / double(b2 - b1));
        return t2 + slope * double(batch - b2);
      };
      for (int batch : batches) {
        BenchCell c;
        c.backend = be.name, c.device = be.device, c.op = op, c.batch = batch;
        const double predicted = predict(batch);
        if (predicted > o.cell_budget) {
          char why[160];
          std::snprintf(why, sizeof why, "predicted %.1f s a call, over the cell budget of %.1f s", predicted, o.cell_budget);
          c.skipped = why;
        } else {
          const Inputs& in = inputs.at(batch);
          const std::vector<int> rows = parity_rows(batch, op == BenchOp::Projection ? 64 : 512);
          auto key = std::make_pair(int(op), batch);
          if (!references.count(key)) references.emplace(key, reference_outcome(net, o, op, in, rows));
          // The first call of an evaluator and operation pays for threads, buffers and caches
          // once; it is not timed.
          if (seen.empty()) call(*e, net, o, op, in, batch, nullptr, rows);
          Outcome got;
          Call first = call(*e, net, o, op, in, batch, &got, rows);
          double wall = first.seconds, device = first.device, compute = first.compute;
          c.calls = 1;
          while (wall < o.min_seconds) {
            const Call k = call(*e, net, o, op, in, batch, nullptr, rows);
            wall += k.seconds, device += k.device, compute += k.compute, ++c.calls;
          }
          c.wall_s = wall / c.calls;
          if (first.device >= 0) c.device_s = device / c.calls, c.compute_s = compute / c.calls;
          c.items_per_s = batch / c.wall_s;
          c.parity = parity(op, got, references.at(key), D, o, in, rows);
          c.parity_rows = int(rows.size());
          c.parity_ok = c.parity <= (op == BenchOp::Projection ? o.projection_tolerance : o.tolerance);
          rep.parity_ok = rep.parity_ok && c.parity_ok;
          seen.emplace_back(batch, c.wall_s);
        }
        rep.cells.push_back(c);
        if (progress) progress(++done, total);
      }
    }
  }
  for (BenchCell& c : rep.cells)
    for (const BenchCell& cpu : rep.cells)
      if (cpu.backend == "cpu" && cpu.op == c.op && cpu.batch == c.batch && cpu.skipped.empty() && c.skipped.empty())
        c.ratio_to_cpu = c.items_per_s / cpu.items_per_s;
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return rep;
}

}  // namespace nrmf
