// RMF-Grad and the RMF-Integrator on the shipped model and real motion:
// projection lowers f and brings noisy poses closer to their clean source; the integrator
// without projection reproduces clean data exactly and with projection stays on the set;
// generation's stop at the pose boundary keeps poses plausible without the projection's jolts.
#include <gtest/gtest.h>

#include <random>

#include "host/import/import.hpp"
#include "host/model/backend.hpp"
#include "kernels/projection/rmf_integrator.hpp"
#include "host/motion/states.hpp"
#include "host/model/scoring.hpp"
#include "host/tto/generate.hpp"
#include "test_support.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

constexpr int J = kModelledJoints;

std::string shipped_model() {
  const std::string p = std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5";
  return std::filesystem::exists(p) ? p : "";
}

MotionStates walk_states() {
  const std::string path = test::data_file("cmu/07_05.bvh");
  return path.empty() ? MotionStates{} : compute_states(import_file(path).motion);
}

}  // namespace

TEST(RmfGrad, NoisyPosesMoveTowardTheirCleanSource) {
  const std::string model_path = shipped_model();
  NRMF_REQUIRE_DATA(model_path);
  const MotionStates st = walk_states();
  NRMF_REQUIRE_DATA(std::string(st.frames ? "ok" : ""));
  const Model model = load_model(model_path);
  auto pose = mlp::make_fast_evaluator(model.field(FieldKind::Pose));
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  const int batch = std::min(200, st.frames);
  std::vector<Quatd> clean(st.theta.begin(), st.theta.begin() + long(batch) * J), noisy = clean;
  for (auto& q : noisy) q = so3::canonical_hemisphere(so3::plus(q, Vector3d(Vector3d(n(rng), n(rng), n(rng)).normalized() * 0.3)));
  double before = 0, after = 0;
  for (int i = 0; i < batch; ++i) before += so3::pose_distance(&noisy[size_t(i) * J], &clean[size_t(i) * J], J);
  for (PoseStepRule rule : {PoseStepRule::Group, PoseStepRule::Nrdf}) {
    auto theta = noisy;
    ProjectionOptions o;
    o.rule = rule;
    const auto res = project_poses(*pose, theta.data(), batch, o);
    after = 0;
    int decreased = 0;
    for (int i = 0; i < batch; ++i) {
      after += so3::pose_distance(&theta[size_t(i) * J], &clean[size_t(i) * J], J);
      decreased += res[i].f_final < res[i].f_initial;
    }
    EXPECT_EQ(decreased, batch);
    EXPECT_LT(after, 0.8 * before) << "mean d_R to the clean pose: " << before / batch << " -> " << after / batch;
  }
}

TEST(RmfIntegrator, WithoutProjectionReproducesCleanData) {
  const std::string model_path = shipped_model();
  NRMF_REQUIRE_DATA(model_path);
  const MotionStates st = walk_states();
  NRMF_REQUIRE_DATA(std::string(st.frames ? "ok" : ""));
  const Model model = load_model(model_path);
  IntegratorOptions o;
  o.project = false;
  const int steps = std::min(60, st.frames - 1);
  const Rollout r = integrate(cpu_field_set(model), st.theta.data(), st.omega.data(), st.acc.data(), steps, o);
  double worst = 0;
  for (size_t i = 0; i < r.theta.size(); ++i) worst = std::max(worst, so3::geodesic_distance(r.theta[i], st.theta[i]));
  EXPECT_LT(worst, 1e-9);
}

TEST(RmfIntegrator, ProjectedRolloutStaysOnThePlausibleSet) {
  const std::string model_path = shipped_model();
  NRMF_REQUIRE_DATA(model_path);
  const MotionStates st = walk_states();
  NRMF_REQUIRE_DATA(std::string(st.frames ? "ok" : ""));
  const Model model = load_model(model_path);
  IntegratorOptions on, off;
  off.project = false;
  // A free rollout is chaotic: a change in the last bit of one field value (another instruction
  // set, a batch of one sample against one of many) moves a single 5 s rollout to other poses
  // after a second or so. The claim is about rollouts on average: 8 perturbed starts.
  for (const char* path : {"tiled", "eigen"}) {
    const FieldSet fields = std::string(path) == "tiled"
                                ? cpu_field_set(model)
                                : make_field_set(model, [](const mlp::FieldNet& n, FieldKind) { return mlp::make_eigen_evaluator(n); });
    double fp_on = 0, fp_off = 0, fv_on = 0, fv_off = 0, first = 0;
    for (int seed = 0; seed < 8; ++seed) {
      // Start from a perturbed state and roll out 150 steps (5 s) with no acceleration proposal.
      std::vector<Quatd> th(st.theta.begin(), st.theta.begin() + J);
      std::vector<Vector3d> w(st.omega.begin(), st.omega.begin() + J);
      std::mt19937 rng(5 + seed);
      std::normal_distribution<double> n(0, 1);
      for (auto& q : th) q = so3::plus(q, Vector3d(Vector3d(n(rng), n(rng), n(rng)).normalized() * 0.15));
      for (auto& v : w) v += Vector3d(n(rng), n(rng), n(rng)) * 1.0;
      const Rollout a = integrate(fields, th.data(), w.data(), nullptr, 150, on);
      const Rollout b = integrate(fields, th.data(), w.data(), nullptr, 150, off);
      for (const auto& q : a.theta) ASSERT_TRUE(std::isfinite(q.w));
      auto mean = [](const std::vector<float>& v, size_t count) {
        double s = 0;
        for (size_t i = 0; i < count; ++i) s += v[i];
        return s / double(count);
      };
      fp_on += mean(a.f_pose, a.f_pose.size()) / 8, fp_off += mean(b.f_pose, b.f_pose.size()) / 8;
      fv_on += mean(a.f_velocity, a.f_velocity.size()) / 8, fv_off += mean(b.f_velocity, b.f_velocity.size()) / 8;
      first = std::max(first, mean(a.f_pose, 30));
    }
    // Measured: pose f 0.06-0.07 projected against 0.73 unprojected, velocity f 0.03-0.06
    // against 0.11 (the fast path on each instruction set, and the Eigen path).
    EXPECT_LT(fp_on, 0.25 * fp_off) << path << ": " << fp_on << " vs " << fp_off;
    EXPECT_LT(fv_on, 0.75 * fv_off) << path << ": " << fv_on << " vs " << fv_off;
    // The first second stays near clean-data values.
    EXPECT_LT(first, 0.05) << path;
  }
}

// The stop at the pose boundary against a finite difference of the pose field: a joint whose
// velocity raised f loses exactly that part (f no longer rises along it), a joint whose velocity
// lowered f keeps it, the speed never grows, and a state already on the set is left alone.
TEST(RmfIntegrator, StopAtPoseBoundaryRemovesOnlyTheOutwardVelocity) {
  const std::string model_path = shipped_model();
  NRMF_REQUIRE_DATA(model_path);
  const MotionStates st = walk_states();
  NRMF_REQUIRE_DATA(std::string(st.frames ? "ok" : ""));
  const Model model = load_model(model_path);
  const FieldSet fields = cpu_field_set(model);
  mlp::FieldEvaluator& pose = fields[FieldKind::Pose];
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0, 1);
  std::vector<Quatd> th(st.theta.begin(), st.theta.begin() + J);
  for (auto& q : th) q = so3::canonical_hemisphere(so3::plus(q, Vector3d(Vector3d(n(rng), n(rng), n(rng)).normalized() * 0.3)));
  std::vector<Vector3d> w(J);
  for (auto& v : w) v = Vector3d(n(rng), n(rng), n(rng));
  auto f_at = [&](const std::vector<Quatd>& q) {
    std::vector<float> x(size_t(J) * 4);
    field_features(FieldKind::Pose, q.data(), nullptr, nullptr, 1.0, x.data());
    float f = 0;
    pose.forward(x.data(), 1, &f);
    return double(f);
  };
  // Central difference of f along joint j's velocity.
  auto rate = [&](int j, const Vector3d& v) {
    const double h = 1e-3;
    std::vector<Quatd> a = th, b = th;
    a[size_t(j)] = so3::plus(th[size_t(j)], Vector3d(h * v));
    b[size_t(j)] = so3::plus(th[size_t(j)], Vector3d(-h * v));
    return (f_at(a) - f_at(b)) / (2 * h);
  };
  ASSERT_GT(f_at(th), 0.01);
  std::vector<Vector3d> stopped = w;
  stop_at_pose_boundary(pose, th.data(), stopped.data(), 1, 2e-3);
  int outward = 0, inward = 0;
  for (int j = 0; j < J; ++j) {
    const double before = rate(j, w[size_t(j)]), after = rate(j, stopped[size_t(j)]);
    EXPECT_LE(stopped[size_t(j)].norm(), w[size_t(j)].norm() + 1e-12) << "joint " << j;
    if (before > 1e-3) {
      ++outward;
      EXPECT_LT(std::abs(after), 0.05 * before) << "joint " << j << ": df/dt " << before << " -> " << after;
    } else if (before < -1e-3) {
      ++inward;
      EXPECT_LT((stopped[size_t(j)] - w[size_t(j)]).norm(), 1e-12) << "joint " << j;
    }
  }
  EXPECT_GT(outward, 2);
  EXPECT_GT(inward, 2);
  // On the set (clean frame 0 scores below the tolerance) nothing moves.
  std::vector<Quatd> clean(st.theta.begin(), st.theta.begin() + J);
  const double tol = std::max(2e-3, 2 * f_at(clean));
  std::vector<Vector3d> kept = w;
  stop_at_pose_boundary(pose, clean.data(), kept.data(), 1, tol);
  for (int j = 0; j < J; ++j) EXPECT_EQ(kept[size_t(j)], w[size_t(j)]);
}

// Generation's stop at the pose boundary (GenerateOptions) against the same rollout without it,
// from states of a real walk (`generate --from`): both keep poses far more plausible than no
// projection, and the stop cuts the joint accelerations (measured from 320 training states: 5.93
// vs 19.39 m/s^2 without the stop, data 3.87; results/generate).
TEST(Generate, StopAtPoseBoundaryKeepsPosesPlausibleWithoutJolts) {
  const std::string model_path = shipped_model();
  NRMF_REQUIRE_DATA(model_path);
  const std::string walk_path = test::data_file("cmu/07_05.bvh");
  NRMF_REQUIRE_DATA(walk_path);
  const Model model = load_model(model_path);
  const FieldSet fields = cpu_field_set(model);
  const Motion walk = import_file(walk_path).motion;
  auto stats = [&](tto::GenerateOptions o) {
    double acc = 0, f = 0;
    int n = 0;
    for (int k = 0; k < 4; ++k) {
      tto::start_from_frame(walk, 20 + 25 * k, o);
      const Motion m = tto::generate_motion(model, fields, 60, uint64_t(k), o);
      const auto p = m.joint_positions();
      const int Jp = m.joints();
      for (int t = 1; t + 1 < m.frames; ++t)
        for (int j = 0; j < Jp; ++j, ++n)
          // Root-relative, as generate_experiment measures it: the root follows the feet, not the step.
          acc += ((p[size_t(t + 1) * Jp + j] - p[size_t(t + 1) * Jp] - 2 * (p[size_t(t) * Jp + j] - p[size_t(t) * Jp]) +
                   p[size_t(t - 1) * Jp + j] - p[size_t(t - 1) * Jp]) *
                  m.fps * m.fps)
                     .norm();
      const auto s = score_motion(model, fields, m);
      for (float v : s.pose) f += v / double(s.pose.size()) / 4;
    }
    return std::make_pair(acc / n, f);
  };
  tto::GenerateOptions stopped, unstopped, none;
  unstopped.integrator.stop_at_pose_boundary = false;
  none.project = false;
  const auto g = stats(stopped), h = stats(unstopped), u = stats(none);
  EXPECT_LT(g.first, 0.7 * h.first) << "accelerations " << g.first << " vs " << h.first;
  EXPECT_LT(g.second, 0.2 * u.second) << "pose f " << g.second << " vs unprojected " << u.second;
  // The stop also keeps the poses nearer the set than the tug of war without it.
  EXPECT_LT(g.second, h.second) << "pose f " << g.second << " vs " << h.second << " without the stop";
}
