// TTO energies: every analytic gradient against central finite differences over root
// translations, right perturbations of all local rotations and bone lengths.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>

#include "host/report/motion_metrics.hpp"
#include "host/model/model.hpp"
#include "host/model/backend.hpp"
#include "host/tto/body_scale.hpp"
#include "host/tto/denoise.hpp"
#include "host/import/import.hpp"
#include "host/motion/synthetic.hpp"
#include "test_support.hpp"
#include "walk_trials.hpp"
#include "host/tto/position_terms.hpp"
#include "host/tto/prior.hpp"
#include "host/tto/prior_energies.hpp"
#include "host/tto/fit2d.hpp"
#include "host/tto/generate.hpp"
#include "host/tto/grounding.hpp"
#include "host/tto/inbetween.hpp"
#include "host/tto/langevin.hpp"
#include "host/training/trajectory_training.hpp"
#include "host/tto/initialise.hpp"
#include "host/tto/library_fill.hpp"
#include "host/tto/smoothing.hpp"
#include "host/tto/stage_report.hpp"
#include "kernels/error.hpp"
#include "kernels/projection/rmf_grad.hpp"

using namespace nrmf;
using namespace nrmf::tto;
using Eigen::Vector3d;

namespace {

Variables random_motion(int T, uint64_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 0.3);
  Variables v;
  v.base = canonical_body();
  v.frames = T;
  v.bone = v.base.bone_lengths();
  for (int t = 0; t < T; ++t) {
    v.root.emplace_back(0.1 * t, 0.9, 0.05 * t);
    for (int j = 0; j < 22; ++j) v.rot.push_back(so3::canonical_hemisphere(so3::exp_quat(Vector3d(n(rng), n(rng), n(rng)))));
  }
  return v;
}

mlp::FieldNet smooth_net(int in_dim) {
  mlp::FieldNetSpec s;
  s.parents = mlp::modelled_parents();
  s.in_dim = in_dim;
  s.dec_hidden = {32, 16};
  s.beta = 5.0f;  // smooth enough for finite differences through float evaluation
  mlp::FieldNet net = mlp::FieldNet::create(s, 40 + in_dim);
  for (const auto& l : net.dec)
    for (int o = 0; o < l.out; ++o) net.params[l.b + o] = 0.3f;
  return net;
}

// Compares the analytic gradient of `energy` with central differences (h = 1e-2 for the field
// priors: the fields return float32, so smaller steps drown in rounding); `tol` relative to the
// largest gradient entry.
void check(const Variables& v0, const std::function<double(const Variables&, Gradient*)>& energy, double h, double tol, const char* what) {
  Gradient g(v0);
  energy(v0, &g);
  double scale = 0, worst = 0;
  for (const auto& x : g.rot) scale = std::max(scale, x.cwiseAbs().maxCoeff());
  for (const auto& x : g.root) scale = std::max(scale, x.cwiseAbs().maxCoeff());
  for (double x : g.bone) scale = std::max(scale, std::abs(x));
  ASSERT_GT(scale, 0.0) << what;
  auto fd = [&](const std::function<void(Variables&, double)>& move) {
    Variables p = v0, m = v0;
    move(p, h);
    move(m, -h);
    return (energy(p, nullptr) - energy(m, nullptr)) / (2 * h);
  };
  for (int t = 0; t < v0.frames; ++t) {
    for (int j = 0; j < 22; j += 3)
      for (int a = 0; a < 3; ++a) {
        const double d = fd([&](Variables& x, double s) {
          x.rot[size_t(t) * 22 + j] = so3::plus(x.rot[size_t(t) * 22 + j], Vector3d(Vector3d::Unit(a) * s));
        });
        worst = std::max(worst, std::abs(d - g.rot[size_t(t) * 22 + j][a]));
      }
    for (int a = 0; a < 3; ++a) {
      const double d = fd([&](Variables& x, double s) { x.root[t][a] += s; });
      worst = std::max(worst, std::abs(d - g.root[t][a]));
    }
  }
  for (int m = 1; m < 22; m += 4) {
    const double d = fd([&](Variables& x, double s) { x.bone[m] += s; });
    worst = std::max(worst, std::abs(d - g.bone[m]));
  }
  EXPECT_LT(worst / scale, tol) << what << ": worst abs error " << worst << " of gradient scale " << scale;
}

}  // namespace

TEST(TtoEnergies, JointsDataTermGradient) {
  const Variables v = random_motion(4, 1);
  std::vector<Vector3d> y;
  std::vector<double> mask;
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0, 0.1);
  for (int i = 0; i < 4 * 22; ++i) y.push_back(Vector3d(n(rng), 0.9 + n(rng), n(rng))), mask.push_back(i % 5 == 0 ? 0.0 : 1.0);
  check(
      v, [&](const Variables& x, Gradient* g) { return joints_energy(x, y, mask, g); }, 1e-6, 1e-6, "joints");
}

TEST(TtoEnergies, SmoothnessGradient) {
  const Variables v = random_motion(5, 3);
  check(
      v, [&](const Variables& x, Gradient* g) { return smoothness(x, 2.0, g); }, 1e-6, 1e-6, "smoothness");
}

// Several position terms on one kinematics pass, over enough frames that the frames run in
// parallel: one backward pass must equal the finite differences of the weighted sum.
TEST(TtoEnergies, PositionTermsShareOnePass) {
  const Variables v = random_motion(40, 9);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 0.05);
  std::vector<Eigen::Vector3d> y(size_t(v.frames) * v.base.size());
  const Skeleton s = v.skeleton();
  forward_kinematics(s, v.frames, v.root.data(), v.rot.data(), y.data());
  for (auto& p : y) p += Eigen::Vector3d(n(rng), n(rng), n(rng));
  check(
      v,
      [&](const Variables& x, Gradient* g) {
        PositionTerms p(x, g != nullptr);
        const double e = p.joints(y, {}, 0.7) + p.smoothness(3.0);
        p.add_gradient(g);
        return e;
      },
      1e-6, 1e-6, "joints + smoothness");
}

// The priors over windows judge the prior body (Variables::prior_bone): its pull goes back
// through that body's kinematics to the rotations and the root, never to the optimised bones.
TEST(TtoEnergies, PriorBodyTermsGradient) {
  Variables v = random_motion(30, 4);
  v.prior_bone = v.bone;
  for (size_t j = 0; j < v.prior_bone.size(); ++j) v.prior_bone[j] *= 0.8 + 0.02 * double(j % 7);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 0.05);
  std::vector<Eigen::Vector3d> y = prior_positions(v), z(y.size());
  for (auto& p : y) p += Eigen::Vector3d(n(rng), n(rng), n(rng));
  forward_kinematics(v.skeleton(), v.frames, v.root.data(), v.rot.data(), z.data());
  for (auto& p : z) p += Eigen::Vector3d(n(rng), n(rng), n(rng));
  check(
      v,
      [&](const Variables& x, Gradient* g) {
        PositionTerms p(x, g != nullptr);
        const double e = p.joints(z, {}, 0.5) + p.prior_joints(y, {}, 0.9);
        p.add_gradient(g);
        return e;
      },
      1e-6, 1e-6, "joints + prior-body joints");
  // Without a prior body, prior_joints is joints.
  Variables own = v;
  own.prior_bone.clear();
  PositionTerms a(own, false), b(own, false);
  EXPECT_EQ(a.prior_joints(y, {}, 0.9), b.joints(y, {}, 0.9));
  // The prior body's joints are its bones' FK, not the optimised skeleton's.
  const std::vector<Eigen::Vector3d> q = prior_positions(v);
  EXPECT_GT((q[5] - z[5]).norm(), 1e-3);
}

// Foot terms: contact weights that vary by frame and foot, and a floor between the feet's heights
// so some points are below it and some above.
TEST(TtoEnergies, FootContactAndPenetrationGradients) {
  const Variables v = random_motion(36, 12);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> contact(size_t(v.frames) * 4);
  for (auto& c : contact) c = u(rng) < 0.3 ? 0.0 : u(rng);
  std::vector<Eigen::Vector3d> P(size_t(v.frames) * v.base.size());
  const Skeleton s = v.skeleton();
  forward_kinematics(s, v.frames, v.root.data(), v.rot.data(), P.data());
  std::vector<double> heights;
  for (int t = 0; t < v.frames; ++t)
    for (int j : kFootJoints) heights.push_back(P[size_t(t) * v.base.size() + j].y());
  std::nth_element(heights.begin(), heights.begin() + long(heights.size() / 2), heights.end());
  const double floor = heights[heights.size() / 2];
  check(
      v,
      [&](const Variables& x, Gradient* g) {
        PositionTerms p(x, g != nullptr);
        const double e = p.foot_contact(contact, 5.0) + p.floor_penetration(floor, 20.0);
        p.add_gradient(g);
        return e;
      },
      1e-6, 1e-5, "foot contact + penetration");
  PositionTerms p(v, false);
  EXPECT_GT(p.floor_penetration(floor, 1.0), 0.0);
  EXPECT_GT(p.foot_contact(contact, 1.0), 0.0);
}

// Scene terms: a box the random body reaches into, contact weights that vary, and the
// analytic gradient through the grid's trilinear interpolant.
TEST(TtoEnergies, ScenePenetrationAndContactGradients) {
  const Variables v = random_motion(12, 21);
  const Vector3d centre(0.5, 0.6, 0.3), half(0.4, 0.35, 0.5);
  auto box = [&](const Vector3d& p) {
    const Vector3d q = (p - centre).cwiseAbs() - half;
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  };
  const SceneSdf scene = sample_sdf(box, Vector3d(-1.5, -0.5, -1.5), Vector3d(2.5, 2.5, 2.5), 97);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> contact(size_t(v.frames) * 4);
  for (auto& c : contact) c = u(rng) < 0.3 ? 0.0 : u(rng);
  const std::vector<ScenePoint> points = body_scene_points();
  EXPECT_EQ(points.size(), 1u + 3 * 21);
  PositionTerms p(v, false);
  ASSERT_GT(p.scene_penetration(scene, points, 1.0), 0.0);
  check(
      v,
      [&](const Variables& x, Gradient* g) {
        PositionTerms q(x, g != nullptr);
        const double e = q.scene_penetration(scene, points, 300.0) + q.scene_contact(scene, contact, 20.0);
        q.add_gradient(g);
        return e;
      },
      1e-6, 1e-4, "scene penetration + contact");
}

// The floor terms are the scene terms of a plane: spheres of radius 0 on the foot joints.
TEST(TtoEnergies, APlaneSceneIsTheFloorTerm) {
  const Variables v = random_motion(20, 14);
  const double floor = 0.55;
  const SceneSdf plane = sample_sdf([&](const Vector3d& p) { return p.y() - floor; }, Vector3d(-3, -1, -3), Vector3d(5, 3, 5), 9);
  std::vector<ScenePoint> feet;
  for (int j : kFootJoints) feet.push_back({j, j, 1.0, 0.0});
  Gradient a(v), b(v);
  PositionTerms p(v, true), q(v, true);
  const double e_floor = p.floor_penetration(floor, 40.0), e_scene = q.scene_penetration(plane, feet, 40.0);
  ASSERT_GT(e_floor, 0.0);
  EXPECT_NEAR(e_scene, e_floor, 1e-6 * e_floor);
  p.add_gradient(&a);
  q.add_gradient(&b);
  for (size_t i = 0; i < a.rot.size(); ++i) EXPECT_LT((a.rot[i] - b.rot[i]).norm(), 1e-5) << i;
  for (size_t t = 0; t < a.root.size(); ++t) EXPECT_LT((a.root[t] - b.root[t]).norm(), 1e-5) << t;
}

TEST(TtoEnergies, PosePriorGradient) {
  const Variables v = random_motion(3, 4);
  const mlp::FieldNet net = smooth_net(4);
  auto e = mlp::make_reference_evaluator(net);
  check(
      v, [&](const Variables& x, Gradient* g) { return pose_prior(*e, x, 1.5, g); }, 1e-2, 2e-3, "pose prior");
}

// The Gaussian rotation prior as an energy: its gradient, with independent joints and with the
// joint covariance, and its value: zero at the mean, e^2 / (2 s^2) for one joint turned by e.
TEST(TtoEnergies, RotationPriorGradientAndValue) {
  std::mt19937 rng(12);
  std::normal_distribution<double> n(0, 1);
  RotationPrior p;
  for (int j = 0; j < 22; ++j) {
    p.mean[size_t(j)] = so3::exp_quat(Vector3d(0.3 * Vector3d(n(rng), n(rng), n(rng))));
    Eigen::Matrix3d a;
    for (int k = 0; k < 9; ++k) a(k / 3, k % 3) = 0.2 * n(rng);
    p.covariance[size_t(j)] = a * a.transpose() + 0.05 * Eigen::Matrix3d::Identity();
  }
  ASSERT_TRUE(p.update_whitening());
  const Variables v = random_motion(3, 8);
  auto energy = [&](const Variables& x, Gradient* g) { return rotation_prior_energy(p, x, 0.7, g); };
  check(v, energy, 1e-4, 1e-5, "rotation prior, independent joints");
  Eigen::MatrixXd a(63, 63);
  for (int k = 0; k < a.size(); ++k) a(k) = 0.05 * n(rng);
  p.joint_covariance = a * a.transpose() + 0.05 * Eigen::MatrixXd::Identity(63, 63);
  ASSERT_TRUE(p.update_whitening());
  check(v, energy, 1e-4, 1e-5, "rotation prior, joint covariance");

  RotationPrior iso;
  for (int j = 0; j < 22; ++j) iso.covariance[size_t(j)] = 0.01 * Eigen::Matrix3d::Identity();
  ASSERT_TRUE(iso.update_whitening());
  Variables at_mean = random_motion(1, 9);
  for (auto& q : at_mean.rot) q = Quatd::identity();
  at_mean.rot[5] = so3::exp_quat(Vector3d(0, 0.2, 0));
  EXPECT_NEAR(rotation_prior_energy(iso, at_mean, 1.0, nullptr), 0.5 * 0.04 / 0.01, 1e-9);
  at_mean.rot[5] = Quatd::identity();
  EXPECT_NEAR(rotation_prior_energy(iso, at_mean, 1.0, nullptr), 0.0, 1e-12);
}

TEST(TtoEnergies, VelocityPriorGradient) {
  const Variables v = random_motion(4, 5);
  const mlp::FieldNet net = smooth_net(7);
  auto e = mlp::make_reference_evaluator(net);
  check(
      v, [&](const Variables& x, Gradient* g) { return velocity_prior(*e, x, 1.0, 30.0, g); }, 1e-2, 2e-3, "velocity prior");
}

TEST(TtoEnergies, AccelerationPriorGradient) {
  const Variables v = random_motion(5, 6);
  const mlp::FieldNet net = smooth_net(10);
  auto e = mlp::make_reference_evaluator(net);
  check(
      v, [&](const Variables& x, Gradient* g) { return acceleration_prior(*e, x, 1.0, 30.0, g); }, 1e-2, 2e-3, "acceleration prior");
}

// The squared penalty: w f^2 with gradient 2 w f grad f, for all three priors; and it is the square
// of the linear energy's per-sample values (one sample: E_sq = E_lin^2 / w).
TEST(TtoEnergies, SquaredPriorsGradientAndValue) {
  const PriorPenalty sq = PriorPenalty::Squared;
  {
    const Variables v = random_motion(3, 4);
    const mlp::FieldNet net = smooth_net(4);
    auto e = mlp::make_reference_evaluator(net);
    check(
        v, [&](const Variables& x, Gradient* g) { return pose_prior(*e, x, 1.5, g, sq); }, 1e-2, 2e-3, "squared pose prior");
    const Variables one = random_motion(1, 9);
    const double lin = pose_prior(*e, one, 2.0, nullptr), squared = pose_prior(*e, one, 2.0, nullptr, sq);
    EXPECT_NEAR(squared, lin * lin / 2.0, 1e-6 * std::max(1.0, lin * lin));
  }
  {
    const Variables v = random_motion(4, 5);
    const mlp::FieldNet net = smooth_net(7);
    auto e = mlp::make_reference_evaluator(net);
    check(
        v, [&](const Variables& x, Gradient* g) { return velocity_prior(*e, x, 1.0, 30.0, g, sq); }, 1e-2, 2e-3, "squared velocity prior");
  }
  {
    const Variables v = random_motion(5, 6);
    const mlp::FieldNet net = smooth_net(10);
    auto e = mlp::make_reference_evaluator(net);
    check(
        v, [&](const Variables& x, Gradient* g) { return acceleration_prior(*e, x, 1.0, 30.0, g, sq); }, 1e-2, 2e-3,
        "squared acceleration prior");
  }
}

TEST(TtoEnergies, ReprojectionGradient) {
  const Variables v = random_motion(3, 7);
  Camera cam;
  cam.t = Eigen::Vector3d(0.1, -0.8, 4.0);  // the body about 4 m in front of the camera
  std::vector<double> kp;
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0, 20);
  for (int i = 0; i < 3 * 22; ++i) kp.insert(kp.end(), {500 + n(rng), 500 + n(rng), i % 7 == 0 ? 0.0 : 0.8});
  check(
      v, [&](const Variables& x, Gradient* g) { return reprojection_energy(x, cam, kp, g); }, 1e-6, 1e-5, "reprojection");
}

// Plain Adam's first step is lr * sign(g) for every coordinate, however small its gradient; with a
// shared scale a coordinate far below its kind's RMS moves by about (1 + kappa) |g| / (kappa RMS)
// of that, while the large ones still move by about lr, and frozen frames do not move at all.
TEST(Adam, SharedScaleDampsSmallGradients) {
  Variables v0 = random_motion(3, 5);
  Gradient g(v0);
  for (auto& x : g.rot) x = Vector3d(1.0, 1.0, 1.0);
  g.rot[22 + 5] = Vector3d(1e-4, 0, 0);  // frame 1, joint 5: a tiny gradient
  g.root[1] = Vector3d(1.0, -1.0, 1.0);
  const std::vector<bool> frozen = {true, false, false};
  auto moved = [&](double kappa, size_t k) {
    Variables v = v0;
    Adam adam(v);
    adam.step(v, g, AdamRates{0.01, 0.004, 0.0, kappa}, frozen, true);
    return so3::minus(v.rot[k], v0.rot[k]).norm();
  };
  const double lr = 0.01;
  EXPECT_NEAR(moved(0.0, 22 + 5), lr, 1e-6);                        // plain Adam: full step for 1e-4
  EXPECT_LT(moved(0.3, 22 + 5), 1e-3 * lr);                         // shared: a tiny step
  EXPECT_NEAR(moved(0.3, 22 + 6), std::sqrt(3.0) * lr, 2e-2 * lr);  // (1, 1, 1) still moves lr per axis
  EXPECT_LT(moved(0.3, 6), 1e-12);                                  // frame 0 is frozen
}

TEST(Camera, ProjectsAndRejectsBadFiles) {
  Camera cam;
  cam.t = Eigen::Vector3d(0, 0, 2);
  const Eigen::Vector2d uv = cam.project(Eigen::Vector3d(0.2, -0.1, 0));
  EXPECT_NEAR(uv.x(), 1000 * 0.1 + 500, 1e-9);
  EXPECT_NEAR(uv.y(), 1000 * -0.05 + 500, 1e-9);
  const auto dir = std::filesystem::temp_directory_path() / "nrmf_test_cam.json";
  auto write = [&](const std::string& s) { std::ofstream(dir) << s; };
  write(R"({"fx":1000,"fy":1000,"cx":500,"cy":500,"width":1000,"height":1000,"R":[[1,0,0],[0,1,0],[0,0,1]],"t":[0,0,3]})");
  EXPECT_NEAR(read_camera(dir.string()).t.z(), 3.0, 1e-12);
  write(R"({"fx":1000,"fy":1000,"cx":500,"cy":500,"width":1000,"height":1000,"R":[[2,0,0],[0,1,0],[0,0,1]],"t":[0,0,3]})");
  EXPECT_THROW(read_camera(dir.string()), Error);
  write(R"({"fx":1000,"fy":1000})");
  EXPECT_THROW(read_camera(dir.string()), Error);
  write("not json");
  EXPECT_THROW(read_camera(dir.string()), Error);
  std::filesystem::remove(dir);
}

TEST(StageReport, ConvergenceIsReportedAndDivergenceRefused) {
  tto::StageReport flat{"flat"};
  for (int i = 0; i < 100; ++i) flat.record(1.0 + std::exp(-0.2 * i));
  flat.finish();
  EXPECT_TRUE(flat.converged) << flat.last_relative_change;
  EXPECT_EQ(flat.iterations, 100);
  EXPECT_DOUBLE_EQ(flat.energy_start, 2.0);

  tto::StageReport falling{"falling"};
  for (int i = 0; i < 100; ++i) falling.record(100.0 - i);
  falling.finish();
  EXPECT_FALSE(falling.converged) << "an energy still falling by 1 per iteration has not converged";

  tto::StageReport nan{"stage II"};
  nan.record(1.0);
  try {
    nan.record(std::nan(""));
    ADD_FAILURE() << "a NaN energy was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("stage II: the optimisation diverged at iteration 1"), std::string::npos) << e.what();
  }
}

// How a stage stops, in a user's words: settled, its budget spent while falling, or rising.
TEST(StageReport, SaysHowEachStageStopped) {
  auto stage = [](const char* name, auto energy) {
    tto::StageReport s{name};
    for (int i = 0; i < 100; ++i) s.record(energy(i));
    s.finish();
    return s;
  };
  const auto settled = stage("a", [](int i) { return 1.0 + std::exp(-0.2 * i); });
  const auto capped = stage("b", [](int i) { return 100.0 - i; });
  const auto rising = stage("c", [](int i) { return i < 80 ? 100.0 - i : 20.0 + 2 * (i - 80); });
  EXPECT_EQ(settled.stopped(), "settled");
  EXPECT_EQ(capped.stopped(), "iteration cap");
  EXPECT_EQ(rising.stopped(), "energy rising");
  const nlohmann::json summary = tto::stages_summary({settled, capped, rising});
  EXPECT_EQ(summary["stages_at_cap"], nlohmann::json::array({"b"}));
  EXPECT_EQ(summary["attention"], nlohmann::json::array({"c"}));
}

// A stage's rates decay over its last part by a half cosine to the final scale, and not before.
TEST(StageRun, RatesDecayOverTheLastPartOfTheStage) {
  tto::StageRun run("s", 100, tto::PriorStage::First, {0.01, 0.004, 0.001, 0.3});
  EXPECT_EQ(tto::stage_rates(run, 99).rotation, 0.01) << "no decay by default";
  run.decay_fraction = 0.4, run.final_scale = 0.1;
  EXPECT_EQ(tto::stage_rates(run, 59).rotation, 0.01);
  double last = 0.01;
  for (int it = 60; it < 100; ++it) {
    const tto::AdamRates r = tto::stage_rates(run, it);
    EXPECT_LT(r.rotation, last);
    EXPECT_NEAR(r.root / r.rotation, 0.4, 1e-12);
    EXPECT_EQ(r.shared_scale, 0.3);
    last = r.rotation;
  }
  EXPECT_NEAR(last, 0.001, 1e-15);
  EXPECT_NEAR(tto::stage_rates(run, 79).rotation, 0.01 * (0.1 + 0.9 * 0.5 * (1 + std::cos(M_PI * 20 / 40))), 1e-15);
}

// Savitzky-Golay keeps polynomials up to its order exactly, also in the one-sided windows at the
// ends, and lowers the noise of a constant signal; a cubic passes a quadratic filter changed.
TEST(Smoothing, SavitzkyGolayKeepsPolynomialsAndRemovesNoise) {
  const int T = 40, J = 2;
  std::vector<Eigen::Vector3d> quad(size_t(T) * J), cubic(quad.size()), noisy(quad.size());
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 0.01);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < J; ++j) {
      const double s = 0.1 * t;
      quad[size_t(t) * J + j] = Eigen::Vector3d(1 + s - 2 * s * s, j + 0.5 * s * s, -s);
      cubic[size_t(t) * J + j] = Eigen::Vector3d(s * s * s, 0, 0);
      noisy[size_t(t) * J + j] = Eigen::Vector3d(1 + n(rng), 2 + n(rng), 3 + n(rng));
    }
  const auto q = nrmf::tto::savitzky_golay(quad, T, J, 4, 2);
  double worst = 0;
  for (size_t i = 0; i < q.size(); ++i) worst = std::max(worst, (q[i] - quad[i]).norm());
  EXPECT_LT(worst, 1e-10);
  const auto c = nrmf::tto::savitzky_golay(cubic, T, J, 4, 2);
  double moved = 0;
  for (size_t i = 0; i < c.size(); ++i) moved = std::max(moved, (c[i] - cubic[i]).norm());
  EXPECT_GT(moved, 1e-3);
  const auto s = nrmf::tto::savitzky_golay(noisy, T, J, 4, 2);
  double before = 0, after = 0;
  for (size_t i = 0; i < s.size(); ++i)
    before += (noisy[i] - Eigen::Vector3d(1, 2, 3)).squaredNorm(), after += (s[i] - Eigen::Vector3d(1, 2, 3)).squaredNorm();
  EXPECT_LT(after, 0.6 * before);
}

// A foot sliding on the floor skates by its speed per frame; the same slide 20 cm up does not count.
TEST(MotionMetrics, FootSkatingCountsOnlyContactFrames) {
  const int T = 10, J = 22;
  std::vector<Eigen::Vector3d> x(size_t(T) * J, Eigen::Vector3d(0, 1, 0));
  for (int t = 0; t < T; ++t)
    for (int f : {7, 8, 10, 11}) x[size_t(t) * J + f] = Eigen::Vector3d(f == 7 ? 0.01 * t : 0.0, f == 7 ? 0.0 : 0.2, 0);
  EXPECT_NEAR(nrmf::report::foot_skating_mm(x, T, J), 10.0, 1e-9);
  for (int t = 0; t < T; ++t) x[size_t(t) * J + 7].y() = 0.3;
  for (int t = 0; t < T; ++t) x[size_t(t) * J + 8].y() = 0.0;  // a planted foot now defines the floor
  EXPECT_NEAR(nrmf::report::foot_skating_mm(x, T, J), 0.0, 1e-12);
}

// Partial observations: hidden joints may be NaN and their values are never read (two different
// garbage values give the same fit), a NaN on a seen joint is refused, and the seen joints are
// still fitted (their error drops well below the noise).
TEST(Denoise, HiddenJointsAreUnknownsNotData) {
  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  const int T = 40, J = 22;
  nrmf::Motion m;
  m.skeleton = model.skeleton;
  m.frames = T;
  m.root.assign(T, Eigen::Vector3d(0, 0.95, 0));
  m.local.assign(size_t(T) * J, nrmf::Quatd::identity());
  for (int t = 0; t < T; ++t) {
    m.root[t].x() = 0.02 * t;
    m.local[size_t(t) * J + 4] = nrmf::so3::exp_quat(Eigen::Vector3d(0.4 + 0.01 * t, 0, 0));  // a bending knee
  }
  const auto gt = m.joint_positions();
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 0.02);
  std::vector<Eigen::Vector3d> y = gt;
  for (auto& p : y) p += Eigen::Vector3d(n(rng), n(rng), n(rng));
  std::vector<double> vis(y.size(), 1.0);
  for (int t = 0; t < T; ++t) vis[size_t(t) * J + 7] = vis[size_t(t) * J + 10] = 0;  // left ankle and foot
  nrmf::tto::DenoiseOptions o;
  o.stage1_iterations = o.stage2_iterations = 20;
  o.visibility = vis;
  auto a = y, b = y;
  for (size_t k = 0; k < y.size(); ++k)
    if (vis[k] == 0) a[k].setConstant(std::nan("")), b[k] = Eigen::Vector3d(5, -3, 9);
  const auto ra = nrmf::tto::denoise(model, fields, a, T, o), rb = nrmf::tto::denoise(model, fields, b, T, o);
  double diff = 0, seen_err = 0, noise = 0;
  long seen = 0;
  for (size_t k = 0; k < y.size(); ++k) {
    diff = std::max(diff, (ra.joints[k] - rb.joints[k]).norm());
    if (vis[k] > 0) seen_err += (ra.joints[k] - gt[k]).norm(), noise += (y[k] - gt[k]).norm(), ++seen;
  }
  EXPECT_EQ(diff, 0.0);
  EXPECT_LT(seen_err, 0.7 * noise);
  auto c = a;
  c[0].x() = std::nan("");  // the pelvis is seen
  EXPECT_THROW(nrmf::tto::denoise(model, fields, c, T, o), nrmf::Error);
}

// Long clips in overlapping windows: as accurate as one window over the whole clip (within 10 %),
// no step at the seams (the worst joint acceleration error stays within 1.5x of the whole-clip
// run's), and every window's stages are reported. Real motion, which turns back on itself at the
// end of CMU 01_06 (played forward, then backward), inside an overlap.
TEST(Denoise, WindowsBlendWithoutSeams) {
  const std::string path = test::data_file("cmu/01_06.bvh");
  NRMF_REQUIRE_DATA(path);
  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  const auto full = nrmf::import_file(path).motion.joint_positions();
  const int F = int(full.size() / 22), T = 240;
  std::vector<Eigen::Vector3d> gt;
  for (int t = 0; t < T; ++t) {
    const int u = t < 120 ? F - 120 + t : F - 2 - (t - 120);
    gt.insert(gt.end(), full.begin() + long(u) * 22, full.begin() + long(u + 1) * 22);
  }
  std::mt19937 rng(6);
  std::normal_distribution<double> n(0, 0.04);
  std::vector<Eigen::Vector3d> y = gt;
  for (auto& p : y) p += Eigen::Vector3d(n(rng), n(rng), n(rng));
  nrmf::tto::DenoiseOptions whole;
  whole.stage1_iterations = whole.stage2_iterations = 60;
  nrmf::tto::DenoiseOptions windows = whole;
  windows.window = 160, windows.overlap = 80;
  const auto a = nrmf::tto::denoise(model, fields, y, T, whole), b = nrmf::tto::denoise(model, fields, y, T, windows);
  auto worst_acc = [&](const std::vector<Eigen::Vector3d>& x) {
    double w = 0;
    for (int t = 1; t + 1 < T; ++t)
      for (int j = 0; j < 22; ++j) {
        auto acc = [&](const std::vector<Eigen::Vector3d>& p) {
          return Eigen::Vector3d(p[size_t(t + 1) * 22 + j] - 2 * p[size_t(t) * 22 + j] + p[size_t(t - 1) * 22 + j]);
        };
        w = std::max(w, (acc(x) - acc(gt)).norm());
      }
    return w;
  };
  const double ea = nrmf::report::mpjpe_mm(a.joints, gt), eb = nrmf::report::mpjpe_mm(b.joints, gt);
  EXPECT_LT(eb, 1.1 * ea) << ea << " vs " << eb;
  EXPECT_LT(worst_acc(b.joints), 1.5 * worst_acc(a.joints)) << worst_acc(a.joints) << " vs " << worst_acc(b.joints);
  EXPECT_EQ(b.stages.size(), 2 * a.stages.size());  // windows at 0 and 80
}

// Integrator refinement re-makes frames by projected steps: the result sits lower on the pose
// field than the same run without it (which an unprojected or wrongly indexed step would not do).
TEST(Denoise, IntegratorRefinementLowersThePoseField) {
  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  const nrmf::Motion m = nrmf::synthetic_walk(30);
  auto y = m.joint_positions();
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0, 0.04);
  for (auto& p : y) p += Eigen::Vector3d(n(rng), n(rng), n(rng));
  nrmf::tto::DenoiseOptions o;
  o.stage1_iterations = 10, o.stage2_iterations = 3;
  const auto plain = nrmf::tto::denoise(model, fields, y, 30, o);
  o.refine_every = 1;
  const auto refined = nrmf::tto::denoise(model, fields, y, 30, o);
  auto mean_f = [&](const nrmf::Motion& x) {
    auto e = nrmf::mlp::make_reference_evaluator(model.field(nrmf::FieldKind::Pose));
    std::vector<float> in(size_t(x.frames) * 84), f(x.frames);
    for (int t = 0; t < x.frames; ++t)
      nrmf::field_features(nrmf::FieldKind::Pose, &x.local[size_t(t) * 22 + 1], nullptr, nullptr, 1.0, &in[size_t(t) * 84]);
    e->forward(in.data(), x.frames, f.data());
    double s = 0;
    for (float v : f) s += v;
    return s / x.frames;
  };
  EXPECT_LT(mean_f(refined.motion), 0.8 * mean_f(plain.motion)) << mean_f(plain.motion) << " vs " << mean_f(refined.motion);
}

// fit_rest_directions: joints from a body whose hips and collars sit at other angles than the
// canonical rest's (as Bandai's do) are out of reach of the canonical configuration, whatever the
// rotations; with the fitted directions the IK reaches them, and the fitted configuration keeps
// the true angles between siblings.
// 4 cm of white noise on a walk whose collars sit on spine3 (as CMU's do): the bone vectors' noise
// is 2 sigma^2 per coordinate, and taking the smoothed share of it off the squared lengths leaves
// the zero-length collars under half of the centimetres the smoothed joints alone measure; the
// gain of a wide Gaussian kernel is 1 / (2 sigma sqrt(pi)).
TEST(Initialise, DebiasedBonesTakeTheNoiseOffTheirLengths) {
  Motion m = synthetic_walk(150);
  const int T = m.frames, J = m.joints();
  const int collars[] = {m.skeleton.index_of("left_collar"), m.skeleton.index_of("right_collar")};
  for (int c : collars) m.skeleton.offsets[size_t(c)].setZero();
  const std::vector<Vector3d> clean = m.joint_positions();
  std::vector<Vector3d> y = clean;
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0, 0.04);
  for (auto& p : y) p += Vector3d(n(rng), n(rng), n(rng));
  EXPECT_NEAR(bone_noise_variance(m.skeleton, y, T), 2 * 0.04 * 0.04, 0.15 * 2 * 0.04 * 0.04);
  EXPECT_LT(bone_noise_variance(m.skeleton, clean, T), 1e-5) << "a clean walk has next to no noise";
  EXPECT_NEAR(smoothing_noise_gain(4.0), 1 / (2 * 4.0 * std::sqrt(M_PI)), 2e-3);
  EXPECT_EQ(smoothing_noise_gain(0.0), 1.0);
  const std::vector<Vector3d> smoothed = masked_gaussian_smooth(y, {}, T, J, 4.0);
  const double noise = smoothed_bone_noise(m.skeleton, y, T, {}, 4.0);
  const std::vector<double> raw = median_bone_lengths(m.skeleton, smoothed, T),
                            fixed = median_bone_lengths(m.skeleton, smoothed, T, {}, noise);
  for (int c : collars) {
    EXPECT_GT(raw[size_t(c)], 0.02);
    EXPECT_LT(fixed[size_t(c)], 0.5 * raw[size_t(c)]);
  }
}

TEST(Initialise, FittedRestDirectionsReachJointsTheCanonicalRestCannot) {
  const Skeleton& canon = canonical_body();
  Skeleton other = canon;
  const int lh = canon.index_of("left_hip"), rh = canon.index_of("right_hip"), lc = canon.index_of("left_collar"),
            rc = canon.index_of("right_collar");
  // Hips raised by 35 deg (about the forward axis, mirrored), collars turned 12 deg back.
  other.offsets[size_t(lh)] = Eigen::AngleAxisd(0.61, Eigen::Vector3d::UnitZ()) * canon.offsets[size_t(lh)];
  other.offsets[size_t(rh)] = Eigen::AngleAxisd(-0.61, Eigen::Vector3d::UnitZ()) * canon.offsets[size_t(rh)];
  other.offsets[size_t(lc)] = Eigen::AngleAxisd(0.21, Eigen::Vector3d::UnitY()) * canon.offsets[size_t(lc)];
  other.offsets[size_t(rc)] = Eigen::AngleAxisd(-0.21, Eigen::Vector3d::UnitY()) * canon.offsets[size_t(rc)];
  Motion m = synthetic_walk(30);
  m.skeleton = other;
  const auto y = m.joint_positions();
  const int T = m.frames;
  const Skeleton fitted = tto::fit_rest_directions(canon, y, T);
  auto angle = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
  };
  for (const auto& [a, b] :
       std::vector<std::pair<int, int>>{{lh, rh}, {lh, canon.index_of("spine1")}, {lc, rc}, {lc, canon.index_of("neck")}})
    EXPECT_NEAR(angle(fitted.offsets[size_t(a)], fitted.offsets[size_t(b)]), angle(other.offsets[size_t(a)], other.offsets[size_t(b)]),
                2e-3)
        << canon.names[size_t(a)] << " / " << canon.names[size_t(b)];
  auto ik_error_mm = [&](bool fit) {
    tto::InitialiseOptions io;
    io.sigma = 0.0, io.ik_iterations = 30, io.fit_rest = fit;
    const Variables v = tto::initialise_from_joints(canon, y, T, io);
    return report::mpjpe_mm(to_motion(v, 30.0).joint_positions(), y);
  };
  const double canonical_mm = ik_error_mm(false), fitted_mm = ik_error_mm(true);
  EXPECT_GT(canonical_mm, 5.0) << "the canonical rest reached the other body: the test shows nothing";
  EXPECT_LT(fitted_mm, 0.5) << "canonical " << canonical_mm;
}

// The rollout start of in-betweening: known frames untouched, the first gap
// frame continues the last known velocity (one projected integrator step), the last gap frame has
// blended into the SLERP towards the target.
TEST(Inbetween, RolloutStartContinuesTheLastVelocityAndBlendsIntoTheTarget) {
  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  const nrmf::Motion m = nrmf::synthetic_walk(40);
  const int start = 15, end = 30, JM = nrmf::kModelledJoints;
  const nrmf::Motion r = nrmf::tto::rollout_inbetween(fields, m, start, end), s = nrmf::tto::slerp_inbetween(m, start, end);
  for (int t = 0; t < m.frames; ++t) {
    if (t >= start && t < end) continue;
    EXPECT_EQ(r.root[t], m.root[t]);
    for (int j = 0; j < m.joints(); ++j) EXPECT_EQ(r.rotation(t, j).dot(m.rotation(t, j)), m.rotation(t, j).dot(m.rotation(t, j))) << t;
  }
  double to_continuation = 0, slerp_to_continuation = 0, end_gap = 0, start_gap = 0;
  for (int j = 1; j <= JM; ++j) {
    const Quatd c = so3::plus(m.rotation(start - 1, j), so3::minus(m.rotation(start - 1, j), m.rotation(start - 2, j)));
    to_continuation += so3::geodesic_distance(r.rotation(start, j), c) / JM;
    slerp_to_continuation += so3::geodesic_distance(s.rotation(start, j), c) / JM;
    start_gap += so3::geodesic_distance(r.rotation(start, j), s.rotation(start, j)) / JM;
    end_gap += so3::geodesic_distance(r.rotation(end - 1, j), s.rotation(end - 1, j)) / JM;
  }
  EXPECT_LT(to_continuation, slerp_to_continuation);
  EXPECT_LT(to_continuation, 0.05);
  EXPECT_LT(end_gap, 0.01);  // 1 - smoothstep(15/16) = 1.1 % of the rollout's drift is left there
  EXPECT_GT(start_gap, 0.0);
}

// Motion matching (library_fill.hpp): a library holding the query's own motion, turned about +y
// and moved, gives back the true gap with k = 1 (the match is rigid-invariant and exact); with
// other clips beside it, the nearest window is still that one; a library with no clip long enough
// gives nothing; and in-betweening pulled to it lands far closer to the truth than SLERP.
TEST(Inbetween, MotionMatchingRecoversAGapItsLibraryHolds) {
  const nrmf::Motion m = nrmf::synthetic_walk(60);
  const std::vector<Vector3d> p = m.joint_positions();
  const int T = m.frames, J = 22, start = 20, end = 35;
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(1.1, Vector3d::UnitY()).toRotationMatrix();
  std::vector<Vector3d> moved(p.size());
  for (size_t i = 0; i < p.size(); ++i) moved[i] = turn * p[i] + Vector3d(3, 0, -2);
  std::vector<Vector3d> other = p;  // the same walk slowed down: a different gap
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < J; ++i) other[size_t(t) * J + i] = p[size_t(t / 2) * J + i];
  const MotionLibrary library(MotionClips{other, moved}, 1);
  LibraryFillOptions one;
  one.k = 1;
  const LibraryFill found = library_fill(library, p, T, start, end, one);
  const std::vector<Vector3d>& fill = found.positions;
  ASSERT_EQ(fill.size(), size_t(end - start) * J);
  EXPECT_EQ(found.blend, 1.0);
  double worst = 0;
  for (int t = start; t < end; ++t)
    for (int i = 0; i < J; ++i) worst = std::max(worst, (fill[size_t(t - start) * J + i] - p[size_t(t) * J + i]).norm());
  EXPECT_LT(worst, 5e-3);  // the library keeps positions to the millimetre, and the base extrapolates them
  LibraryFillOptions four;
  four.k = 4;
  EXPECT_TRUE(
      library_fill(MotionLibrary({std::vector<Vector3d>(p.begin(), p.begin() + 20 * J)}, 1), p, T, start, end, four).positions.empty());
  EXPECT_THROW(library_fill(library, p, T, 0, 10, one), nrmf::Error);
  // A query no window is near falls back towards the base as its nearest distance grows past the
  // reach: a walk with its arms raised, against a library of the plain walk.
  std::vector<Vector3d> raised = p;
  for (int t = 0; t < T; ++t)
    for (int i : {18, 19, 20, 21}) raised[size_t(t) * J + i].y() += 0.5;
  const LibraryFill far = library_fill(library, raised, T, start, end, one);
  EXPECT_GT(far.nearest, 10 * found.nearest) << found.nearest;
  LibraryFillOptions reach = one, no_library = one;
  reach.reach = far.nearest;
  no_library.reach = 1e-30 * far.nearest;  // blend 0: the base alone
  const LibraryFill fallen = library_fill(library, raised, T, start, end, reach);
  const LibraryFill base = library_fill(library, raised, T, start, end, no_library);
  EXPECT_NEAR(fallen.blend, std::exp(-1.0), 1e-9);
  EXPECT_EQ(base.blend, 0.0);
  for (size_t i = 0; i < fallen.positions.size(); ++i) {
    const Vector3d full_step = far.positions[i] - base.positions[i];
    EXPECT_LT((fallen.positions[i] - (base.positions[i] + std::exp(-1.0) * full_step)).norm(), 1e-9);
  }

  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  InbetweenOptions o;
  o.priors.library = &library;
  o.priors.library_k = 1;
  const nrmf::Motion filled = nrmf_inbetween(model, fields, m, start, end, o).motion, slerp = slerp_inbetween(m, start, end);
  const std::vector<Vector3d> pf = filled.joint_positions(), ps = slerp.joint_positions();
  double err = 0, err_slerp = 0;
  for (int t = start; t < end; ++t)
    for (int i = 0; i < J; ++i) {
      err += (pf[size_t(t) * J + i] - p[size_t(t) * J + i]).norm();
      err_slerp += (ps[size_t(t) * J + i] - p[size_t(t) * J + i]).norm();
    }
  EXPECT_LT(err, 0.5 * err_slerp) << err << " vs SLERP " << err_slerp;
  // The model's own library serves when the caller gives none, and `library` in the priors
  // switches it: off, the fill is the one without any library (a few iterations show it).
  nrmf::Model with_library = model;
  with_library.motion_library = std::make_shared<MotionLibrary>(MotionClips{other, moved}, 1);
  o.iterations = 10;
  InbetweenOptions from_model = o;
  from_model.priors.library = nullptr;
  EXPECT_EQ(nrmf_inbetween(with_library, fields, m, start, end, from_model).joints, nrmf_inbetween(model, fields, m, start, end, o).joints);
  InbetweenOptions off = from_model, none = from_model;
  off.priors.use = off.priors.use.without("library");
  nrmf::Model without_library = model;
  without_library.motion_library.reset();
  EXPECT_EQ(nrmf_inbetween(with_library, fields, m, start, end, off).joints,
            nrmf_inbetween(without_library, fields, m, start, end, from_model).joints);
  none.priors.use = Priors::none();
  EXPECT_NE(nrmf_inbetween(with_library, fields, m, start, end, none).joints,
            nrmf_inbetween(with_library, fields, m, start, end, from_model).joints);
}

namespace {

// A 30-frame synthetic walk's joints with 4 cm of noise (seeded), for short denoise runs.
std::vector<Eigen::Vector3d> noisy_walk(const nrmf::Motion& m, uint32_t seed) {
  std::vector<Eigen::Vector3d> y = m.joint_positions();
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 0.04);
  for (auto& p : y) p += Eigen::Vector3d(n(rng), n(rng), n(rng));
  return y;
}

}  // namespace

// The rotation prior's fit and the pose projection after Stage II are reported as stages of their
// own (results as values): each lowers its cost, and with the pose prior off neither runs.
TEST(Denoise, ReportsTheRotationPriorFit) {
  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  const nrmf::Motion m = nrmf::synthetic_walk(30);
  const std::vector<Eigen::Vector3d> y = noisy_walk(m, 10);
  DenoiseOptions o;
  o.stage1_iterations = o.stage2_iterations = 5;
  const TaskResult r = denoise(model, fields, y, m.frames, o);
  ASSERT_EQ(r.stages.size(), 4u);
  EXPECT_EQ(r.stages[0].name, "rotation prior fit");
  EXPECT_GT(r.stages[0].iterations, 0);
  EXPECT_LT(r.stages[0].energy_end, r.stages[0].energy_start);
  // The pose projection after Stage II reports its mean pose f before and after.
  EXPECT_EQ(r.stages[3].name, "pose projection in the joints' metric");
  EXPECT_GT(r.stages[3].iterations, 0);
  EXPECT_LT(r.stages[3].energy_end, 0.5 * r.stages[3].energy_start);
  o.priors.use = parse_priors("velocity,acceleration");
  const TaskResult without = denoise(model, fields, y, m.frames, o);
  ASSERT_EQ(without.stages.size(), 2u);
  EXPECT_EQ(without.stages[0].name, "denoise stage I");
}

// The pose projection in the joints' metric after Stage II: the output's pose f
// falls well below what the optimisation alone leaves, while the joints move a small part of what
// RMF-Grad's own step moves them (on this walk about 2 mm against 23), and no further from the truth.
TEST(Denoise, OutputPoseProjectionLowersTheFieldAndKeepsTheFit) {
  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  const nrmf::Motion m = nrmf::synthetic_walk(30);
  const std::vector<Eigen::Vector3d> y = noisy_walk(m, 12);
  DenoiseOptions on;
  on.stage1_iterations = on.stage2_iterations = 30;
  DenoiseOptions off = on;
  off.priors.metric.max_iterations = 0;
  const TaskResult a = denoise(model, fields, y, m.frames, on), b = denoise(model, fields, y, m.frames, off);
  auto mean_f = [&](const nrmf::Motion& out) {
    std::vector<float> x(size_t(out.frames) * nrmf::kModelledJoints * 4), f(size_t(out.frames));
    for (int t = 0; t < out.frames; ++t)
      nrmf::field_features(nrmf::FieldKind::Pose, &out.local[size_t(t) * out.joints() + 1], nullptr, nullptr, 1.0,
                           &x[size_t(t) * nrmf::kModelledJoints * 4]);
    fields[nrmf::FieldKind::Pose].forward(x.data(), out.frames, f.data());
    double s = 0;
    for (float v : f) s += v;
    return s / out.frames;
  };
  const double fa = mean_f(a.motion), fb = mean_f(b.motion);
  EXPECT_LT(fa, 0.5 * fb) << fa << " against " << fb;
  // RMF-Grad's own step from the same fit, to the same f.
  nrmf::Motion c = b.motion;
  std::vector<nrmf::Quatd> theta(size_t(c.frames) * nrmf::kModelledJoints);
  for (int t = 0; t < c.frames; ++t)
    for (int j = 0; j < nrmf::kModelledJoints; ++j) theta[size_t(t) * nrmf::kModelledJoints + j] = c.rotation(t, j + 1);
  nrmf::ProjectionOptions po;
  po.tolerance = on.priors.metric.tolerance;
  nrmf::project_poses(fields[nrmf::FieldKind::Pose], theta.data(), c.frames, po);
  for (int t = 0; t < c.frames; ++t)
    for (int j = 0; j < nrmf::kModelledJoints; ++j) c.rotation(t, j + 1) = theta[size_t(t) * nrmf::kModelledJoints + j];
  const double moved = nrmf::report::mpjpe_mm(a.joints, b.joints), moved_by_field = nrmf::report::mpjpe_mm(c.joint_positions(), b.joints);
  EXPECT_LT(moved, 0.25 * moved_by_field);
  EXPECT_LT(nrmf::report::mpjpe_mm(a.joints, m.joint_positions()), nrmf::report::mpjpe_mm(b.joints, m.joint_positions()) + 0.5);
}

// The registry makes what a task's switches and its context allow: every registered prior that
// has something to add, in the registry's order; a prior the task cannot use (the library without
// a gap, the window at zero weight, the rotation prior off in in-betweening) is left out, and the
// second stage exists exactly when a temporal field is on.
TEST(Priors, TheRegistryMakesEachSwitchedPrior) {
  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  std::vector<std::string> names;
  for (const nrmf::tto::PriorEntry& e : nrmf::tto::prior_registry()) names.push_back(e.name);
  EXPECT_EQ(names, (std::vector<std::string>{"pose", "rotation", "velocity", "acceleration", "library", "window", "trajectory", "score"}));
  const nrmf::tto::PriorTask task(model, fields);
  nrmf::tto::PriorOptions o;
  EXPECT_EQ(nrmf::tto::make_priors(task, o).names(), "pose,rotation,velocity,acceleration,window,trajectory,score");
  EXPECT_TRUE(nrmf::tto::make_priors(task, o).has_second_stage());
  o.weights.trajectory = 0;
  EXPECT_EQ(nrmf::tto::make_priors(task, o).names(), "pose,rotation,velocity,acceleration,window,score")
      << "a prior at weight 0 is left out";
  o.weights.score = 0;
  EXPECT_EQ(nrmf::tto::make_priors(task, o).names(), "pose,rotation,velocity,acceleration,window");
  o.use = parse_priors("rotation,window");
  const nrmf::tto::PriorSet classical = nrmf::tto::make_priors(task, o);
  EXPECT_EQ(classical.names(), "rotation,window");
  EXPECT_FALSE(classical.has_second_stage());
  EXPECT_TRUE(classical.on_positions(nrmf::tto::PriorStage::First));
  o.weights.window = 0;
  EXPECT_EQ(nrmf::tto::make_priors(task, o).names(), "rotation");
  EXPECT_FALSE(nrmf::tto::make_priors(task, o).on_positions(nrmf::tto::PriorStage::Second));
  EXPECT_EQ(nrmf::tto::make_priors(task, nrmf::tto::inbetween_prior_defaults()).names(), "pose,velocity,acceleration");
  EXPECT_TRUE(nrmf::tto::second_stage_wanted(parse_priors("acceleration")));
  EXPECT_FALSE(nrmf::tto::second_stage_wanted(parse_priors("pose,rotation,window,library")));
}

// The --priors switch: lists parse and name themselves back in the registry's order; "none" is
// the data and smoothness terms alone (exactly the weights-zero optimisation), each name switches
// its own prior and nothing else, and each prior, when on, changes the fit.
TEST(Priors, ListsParseAndSelectTheTerms) {
  using nrmf::tto::parse_priors;
  EXPECT_EQ(parse_priors("pose,rotation,velocity,acceleration,library,window,trajectory,score"), nrmf::tto::Priors{});
  EXPECT_EQ(parse_priors("library,pose").to_string(), "pose,library");
  EXPECT_EQ(parse_priors("window,pose").to_string(), "pose,window");
  EXPECT_EQ(parse_priors("acceleration,rotation").to_string(), "rotation,acceleration");
  EXPECT_EQ(parse_priors("none"), nrmf::tto::Priors::none());
  EXPECT_EQ(nrmf::tto::Priors::none().to_string(), "none");
  for (const char* bad : {"", "posee", "pose,pose", "pose,", "none,pose"}) EXPECT_THROW(parse_priors(bad), nrmf::Error) << bad;
  EXPECT_THROW(nrmf::tto::Priors().has("poses"), nrmf::Error);

  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  const nrmf::Motion m = nrmf::synthetic_walk(30);
  const std::vector<Eigen::Vector3d> y = noisy_walk(m, 9);
  nrmf::tto::DenoiseOptions base;
  base.stage1_iterations = base.stage2_iterations = 15;
  auto run = [&](nrmf::tto::DenoiseOptions o) { return nrmf::tto::denoise(model, fields, y, m.frames, o).joints; };
  nrmf::tto::DenoiseOptions none = base, zero = base, pose = base, stage1 = base, rotation = base, rotation_only = base, vel = base,
                            fields_only = base;
  none.priors.use = nrmf::tto::Priors::none();
  // The weights-zero run keeps the pose field and the rotation prior out of the fibre too, and the
  // pose projection after Stage II off.
  zero.priors.weights.pose = zero.priors.weights.velocity = zero.priors.weights.acceleration = 0, zero.stage2 = false;
  zero.priors.metric.max_iterations = 0;
  zero.priors.rotation_fit_iterations = 0, zero.priors.weights.rotation = 0, zero.priors.weights.window = 0;
  zero.priors.weights.trajectory = 0, zero.priors.weights.score = 0;
  // "pose" is the pose field alone: Stage I with the rotation prior and the window prior at zero.
  pose.priors.use = parse_priors("pose");
  stage1.stage2 = false, stage1.priors.rotation_fit_iterations = 0, stage1.priors.weights.rotation = 0, stage1.priors.weights.window = 0;
  stage1.priors.weights.trajectory = 0, stage1.priors.weights.score = 0;
  // "rotation" is the rotation prior alone, its fit's smoothing over time included (it rode on the
  // velocity switch before): the pose field at zero weight and its projection off.
  rotation.priors.use = parse_priors("rotation");
  rotation_only.stage2 = false, rotation_only.priors.weights.pose = 0, rotation_only.priors.metric.max_iterations = 0;
  rotation_only.priors.weights.window = 0, rotation_only.priors.weights.trajectory = 0, rotation_only.priors.weights.score = 0;
  vel.priors.use = parse_priors("pose,velocity");
  fields_only.priors.use = parse_priors("pose,velocity,acceleration");
  EXPECT_EQ(run(rotation), run(rotation_only));
  nrmf::tto::DenoiseOptions unsmoothed = rotation;
  unsmoothed.priors.rotation_smoothing = 0;
  EXPECT_NE(run(rotation), run(unsmoothed));
  EXPECT_EQ(run(none), run(zero));
  EXPECT_EQ(run(pose), run(stage1));
  const auto full = run(base), only_vel = run(vel), p = run(pose), nn = run(none);
  EXPECT_NE(full, run(fields_only));
  EXPECT_NE(run(fields_only), only_vel);
  EXPECT_NE(only_vel, p);
  EXPECT_NE(p, nn);
  nrmf::tto::DenoiseOptions score = base;
  score.priors.use = parse_priors("score");
  EXPECT_NE(run(score), nn) << "the window denoiser's start and pull";
}

namespace {

double tilt_deg(const Skeleton& s, const std::vector<Quatd>& theta) {
  const Vector3d d = torso_direction(s, Quatd::identity(), theta.data()).normalized();
  return std::acos(std::clamp(d.y(), -1.0, 1.0)) * 180 / M_PI;
}

}  // namespace

TEST(Grounding, KeepUprightBringsABentSpineBackWithinTheLimit) {
  const Skeleton& s = canonical_body();
  std::vector<Quatd> theta(kModelledJoints, Quatd::identity());
  EXPECT_LT(tilt_deg(s, theta), 1.0) << "the rest torso is upright";
  // Bent forward 35 degrees at each of spine1, spine2, spine3 (about the side axis).
  for (int j : {3, 6, 9}) theta[size_t(j - 1)] = so3::exp_quat(Vector3d(35 * M_PI / 180, 0, 0));
  const double before = tilt_deg(s, theta);
  EXPECT_GT(before, 50.0);
  EXPECT_NEAR(keep_upright(s, Quatd::identity(), theta.data(), 20 * M_PI / 180) * 180 / M_PI, before, 1e-6);
  const double after = tilt_deg(s, theta);
  EXPECT_LT(after, before - 0.5 * (before - 20)) << "one call removes most of the excess";
  for (int k = 0; k < 10; ++k) keep_upright(s, Quatd::identity(), theta.data(), 20 * M_PI / 180);
  EXPECT_LT(tilt_deg(s, theta), 20.5);
  EXPECT_GT(tilt_deg(s, theta), 19.0) << "a lean under the limit is kept, not straightened";
  for (int j = 0; j < kModelledJoints; ++j) {
    if (j != 2 && j != 5 && j != 8) {
      EXPECT_TRUE(theta[size_t(j)].dot(Quatd::identity()) > 1 - 1e-12) << "only the spine turns";
    }
  }
}

TEST(Grounding, KeepStandingStraightensTheLongerLegOnly) {
  const Skeleton& s = canonical_body();
  std::vector<Quatd> theta(kModelledJoints, Quatd::identity());
  // Both legs folded: hips flexed 80 degrees, knees 100 (left) and 120 (right).
  theta[0] = theta[1] = so3::exp_quat(Vector3d(-80 * M_PI / 180, 0, 0));
  theta[3] = so3::exp_quat(Vector3d(100 * M_PI / 180, 0, 0));
  theta[4] = so3::exp_quat(Vector3d(120 * M_PI / 180, 0, 0));
  const Quatd right_hip = theta[1], right_knee = theta[4];
  const double first = keep_standing(s, Quatd::identity(), theta.data(), 0.85, 0.2);
  EXPECT_LT(first, 0.85);
  double ratio = first;
  for (int k = 0; k < 40 && ratio < 0.85; ++k) ratio = keep_standing(s, Quatd::identity(), theta.data(), 0.85, 0.2);
  EXPECT_GE(ratio, 0.85);
  EXPECT_GT(keep_standing(s, Quatd::identity(), theta.data(), 0.85, 0.2), 0.85);
  EXPECT_TRUE(theta[1].dot(right_hip) > 1 - 1e-12 && theta[4].dot(right_knee) > 1 - 1e-12) << "the more folded leg is left free";
}

TEST(Grounding, TheRootFollowsThePlantedFeet) {
  // A real walk (the demo's CMU clip) whose root was held in place gets back a path like its own,
  // and its lowest foot joint rests at the foot height.
  const Motion walk = import_file(NRMF_SOURCE_DIR "/examples/motion/cmu_07_07.bvh").motion;
  Motion held = walk;
  held.root.assign(size_t(held.frames), Vector3d(0.5, 0.9, -1.0));
  GroundOptions o;
  o.smooth_sigma = 0;
  ground_on_floor(held, o);
  EXPECT_NEAR(held.root[0].x(), 0.5, 1e-12);
  EXPECT_NEAR(held.root[0].z(), -1.0, 1e-12);
  const Vector3d moved = held.root.back() - held.root.front(), truth = walk.root.back() - walk.root.front();
  EXPECT_GT(truth.norm(), 0.5) << "the synthetic walk walks";
  EXPECT_LT((moved - truth).norm(), 0.3 * truth.norm()) << moved.transpose() << " vs " << truth.transpose();
  const auto P = held.joint_positions();
  for (int t = 0; t < held.frames; ++t) {
    const Vector3d* p = &P[size_t(t) * kCanonicalJoints];
    EXPECT_NEAR(std::min({p[7].y(), p[8].y(), p[10].y(), p[11].y()}), o.foot_height, 1e-9) << t;
  }
}

namespace {

// The model's window prior cost of a motion's joints, each window framed on those joints.
// The window prior's cost of a motion on the body the prior judges it on (the training body:
// docs/method.md).
double window_cost(const nrmf::Model& model, const nrmf::Motion& m, bool training_body = true) {
  const nrmf::WindowPrior& wp = model.window_prior;
  nrmf::Motion on = m;
  const std::vector<double> prior = training_body ? nrmf::tto::prior_bones(model, m.skeleton.bone_lengths()) : std::vector<double>{};
  if (!prior.empty()) on.skeleton = m.skeleton.with_bone_lengths(prior);
  const std::vector<Eigen::Vector3d> p = on.joint_positions();
  return nrmf::window_prior_cost(wp, nrmf::window_frames(wp, p.data(), m.frames, 2), p.data(), nullptr);
}

}  // namespace

// The window prior in fit2d and in-betweening: on, it lowers its own cost against the
// same fit without it; `--priors` without window is exactly the fit with weight 0.
TEST(WindowPrior, Fit2dAndInbetweenFollowIt) {
  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  ASSERT_FALSE(model.window_prior.empty());
  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  const nrmf::Motion m = nrmf::synthetic_walk(30);
  const std::vector<Eigen::Vector3d> truth = m.joint_positions();
  Camera cam;
  cam.t = Eigen::Vector3d(0.0, -0.9, 5.0);
  std::vector<double> kp;
  for (const auto& p : truth) {
    const Eigen::Vector2d uv = cam.project(p);
    kp.insert(kp.end(), {uv.x(), uv.y(), 1.0});
  }
  const std::vector<Eigen::Vector3d> init = noisy_walk(m, 11);
  Fit2dOptions f;
  f.iterations = 40;
  f.priors.use = parse_priors("window");
  f.priors.weights.window = 1e-4;
  // fit2d moves the bones, and the training body takes its size from them at the start only: the
  // cost is measured on the fit's own body here (in-betweening, below, keeps its bones).
  f.priors.training_body = false;
  Fit2dOptions f_zero = f, f_off = f;
  f_zero.priors.weights.window = 0;
  f_off.priors.use = Priors::none();
  const TaskResult with = fit2d(model, fields, cam, kp, init, m.frames, f);
  const TaskResult zero = fit2d(model, fields, cam, kp, init, m.frames, f_zero);
  EXPECT_LT(window_cost(model, with.motion, false), 0.9 * window_cost(model, zero.motion, false));
  EXPECT_EQ(fit2d(model, fields, cam, kp, init, m.frames, f_off).joints, zero.joints);

  const nrmf::Motion walk = nrmf::synthetic_walk(40);
  const int start = 10, end = 30;
  InbetweenOptions b;
  b.iterations = 40;
  b.priors.use = parse_priors("window");
  b.priors.weights.window = 1e-3;
  InbetweenOptions b_zero = b, b_off = b;
  b_zero.priors.weights.window = 0;
  b_off.priors.use = Priors::none();
  const nrmf::Motion filled = nrmf_inbetween(model, fields, walk, start, end, b).motion;
  const nrmf::Motion plain = nrmf_inbetween(model, fields, walk, start, end, b_zero).motion;
  EXPECT_LT(window_cost(model, filled), 0.9 * window_cost(model, plain));
  EXPECT_EQ(nrmf_inbetween(model, fields, walk, start, end, b_off).motion.joint_positions(), plain.joint_positions());
  for (int t = 0; t < walk.frames; ++t) {
    if (t >= start && t < end) continue;
    EXPECT_EQ(filled.root[t], walk.root[t]) << t;
  }
}

// Annealed Langevin sampling on a trajectory field trained on walks: from a walk under 5 cm of
// noise it ends nearer the walks than it started (the field's distance falls to about half), the
// clamped frames keep their values exactly, and a model without the field, or a clip shorter than
// its window, is a clear error.
TEST(Langevin, SamplesTowardsTheFieldsDataAndKeepsTheClampedEntries) {
  const std::vector<nrmf::Trial> trials = nrmf::test::walk_trials({60, 80});
  nrmf::TrajectoryTrainOptions to;
  to.length = 5;
  to.train.steps = 400;
  to.train.batch_noisy = to.train.batch_clean = 128;
  to.train.warmup = 20;
  to.sigma_min = 0.003, to.sigma_max = 0.1;
  nrmf::Model model;
  model.trajectory = nrmf::train_trajectory_field(trials, false, to, nullptr, nullptr);
  const nrmf::FieldSet fields = nrmf::cpu_field_set(nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5"));
  nrmf::FieldSet with;
  with.trajectory = nrmf::mlp::make_fast_evaluator(model.trajectory.net);
  const nrmf::Motion walk = nrmf::synthetic_walk(30);
  const int T = walk.frames, J = 22;
  std::vector<Vector3d> p = walk.joint_positions();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 0.05);
  std::vector<double> clamp(p.size(), 0.0);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < J; ++j) {
      if (t < 3)
        clamp[size_t(t) * J + j] = 1;
      else
        p[size_t(t) * J + j] += Vector3d(g(rng), g(rng), g(rng));
    }
  const std::vector<Vector3d> start = p;
  auto mean_f = [&](const std::vector<Vector3d>& q) {
    nrmf::TrajectoryFieldEvaluator e(model.trajectory, with.trajectory.get());
    e.cost(nrmf::trajectory_windows(model.trajectory, q.data(), T, 1), q.data(), 1.0, nullptr);
    double s = 0;
    for (float f : e.distances()) s += f;
    return s / double(e.distances().size());
  };
  LangevinOptions o;
  o.levels = 10, o.steps = 4, o.sigma_start = 0.05, o.sigma_end = 0.003, o.step = 0.05;
  langevin_sample(model, with, p, T, clamp, o, 9);
  EXPECT_LT(mean_f(p), 0.6 * mean_f(start)) << mean_f(p) << " from " << mean_f(start);
  for (int i = 0; i < 3 * J; ++i) EXPECT_EQ(p[size_t(i)], start[size_t(i)]) << "clamped entry " << i;
  nrmf::Model none;
  EXPECT_THROW(langevin_sample(none, fields, p, T, clamp, o, 9), nrmf::Error);
  std::vector<Vector3d> short_clip(size_t(4) * J, Vector3d::Zero());
  EXPECT_THROW(langevin_sample(model, with, short_clip, 4, {}, o, 9), nrmf::Error);
}

// The window denoiser's annealed in-filling on a real walk (CMU 07_01) with the legs hidden, from legs
// collapsed onto the pelvis: the fill lands near the truth (under half the start's error), the
// seen entries come back exactly as given, and denoise's start with it beats the one without
// (the hidden joints' error under 0.8x). Wrong sizes, a short clip and a model without the
// denoiser are clear errors.
TEST(ScoreFill, FillsHiddenLegsFromTheSeenBodyAndKeepsTheSeenEntries) {
  const std::string path = test::data_file("cmu/07_01.bvh");
  NRMF_REQUIRE_DATA(path);
  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  ASSERT_FALSE(model.window_denoiser.empty());
  const auto full = nrmf::import_file(path).motion.joint_positions();
  const int T = 60, J = 22;
  ASSERT_GE(full.size(), size_t(10 + T) * J);  // 79 frames at 30 fps
  const std::vector<Vector3d> gt(full.begin() + 10 * J, full.begin() + (10 + T) * J);
  std::vector<double> known(gt.size(), 1.0);
  for (int t = 0; t < T; ++t)
    for (int j : {1, 2, 4, 5, 7, 8, 10, 11}) known[size_t(t) * J + j] = 0;
  std::vector<Vector3d> p = gt;
  for (size_t k = 0; k < p.size(); ++k)
    if (known[k] == 0) p[k] = gt[k / J * J];
  auto hidden_error = [&](const std::vector<Vector3d>& q) {
    double s = 0;
    int n = 0;
    for (size_t k = 0; k < q.size(); ++k)
      if (known[k] == 0) s += (q[k] - gt[k]).norm(), ++n;
    return s / n;
  };
  const std::vector<Vector3d> start = p;
  score_fill(model.window_denoiser, model.window_prior, p, T, known, 0.0, ScoreFillOptions{}, 1);
  EXPECT_LT(hidden_error(p), 0.5 * hidden_error(start)) << hidden_error(p) << " from " << hidden_error(start);
  for (size_t k = 0; k < p.size(); ++k) {
    if (known[k] != 0) {
      EXPECT_EQ(p[k], gt[k]) << k;
    }
  }

  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 0.04);
  std::vector<Vector3d> y = gt;
  for (size_t k = 0; k < y.size(); ++k) y[k] = known[k] != 0 ? Vector3d(gt[k] + Vector3d(n(rng), n(rng), n(rng))) : Vector3d::Constant(NAN);
  nrmf::tto::DenoiseOptions o;
  o.stage1_iterations = o.stage2_iterations = 20;
  o.visibility = known;
  nrmf::tto::DenoiseOptions without = o;
  without.score_fill_hidden = false;
  const double with_fill = hidden_error(nrmf::tto::denoise(model, fields, y, T, o).joints);
  const double without_fill = hidden_error(nrmf::tto::denoise(model, fields, y, T, without).joints);
  EXPECT_LT(with_fill, 0.8 * without_fill) << with_fill << " against " << without_fill;

  std::vector<Vector3d> short_clip(size_t(10) * J, Vector3d::Zero());
  EXPECT_THROW(score_fill(model.window_denoiser, model.window_prior, short_clip, 10, std::vector<double>(short_clip.size(), 1.0), 0.0,
                          ScoreFillOptions{}, 1),
               nrmf::Error);
  EXPECT_THROW(score_fill(model.window_denoiser, model.window_prior, p, T, {}, 0.0, ScoreFillOptions{}, 1), nrmf::Error);
  EXPECT_THROW(score_fill(nrmf::WindowDenoiser{}, model.window_prior, p, T, known, 0.0, ScoreFillOptions{}, 1), nrmf::Error);
}

// The two rules of score_fill with nothing known, from one pose held still: the reverse-time
// SDE is a sampler, its windows as far from the window Gaussian's mean as real motion's (their
// cost within 0.3x-3x a real walk's; 0.4x here, the generated variance's share), two seeds giving
// two motions; the denoising rule without fresh noise is an estimate that collapses toward the
// mean (its cost under a third of the sampler's; 0.05x here).
TEST(ScoreFill, TheReverseSdeSamplesWhereTheDenoisingRuleCollapses) {
  const std::string path = test::data_file("cmu/07_01.bvh");
  NRMF_REQUIRE_DATA(path);
  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const auto full = nrmf::import_file(path).motion.joint_positions();
  const int T = 40, J = 22;
  ASSERT_GE(full.size(), size_t(20 + T) * J);
  const std::vector<Vector3d> real(full.begin() + 20 * J, full.begin() + (20 + T) * J);
  std::vector<Vector3d> still(real.size());
  for (int t = 0; t < T; ++t) std::copy_n(real.begin(), J, still.begin() + size_t(t) * J);
  const std::vector<double> none(still.size(), 0.0);
  auto cost = [&](const std::vector<Vector3d>& p) {
    return nrmf::window_prior_cost(model.window_prior, nrmf::window_frames(model.window_prior, p.data(), T, 2), p.data(), nullptr);
  };
  const ScoreFillOptions sde = GenerateOptions().score;
  ScoreFillOptions denoising = sde;
  denoising.rule = ScoreFillOptions::Rule::Denoise, denoising.levels = 12, denoising.steps = 12, denoising.renoise = 0;
  std::vector<Vector3d> a = still, b = still, c = still;
  score_fill(model.window_denoiser, model.window_prior, a, T, none, 0.0, sde, 1);
  score_fill(model.window_denoiser, model.window_prior, b, T, none, 0.0, sde, 2);
  score_fill(model.window_denoiser, model.window_prior, c, T, none, 0.0, denoising, 1);
  double apart = 0;
  for (size_t k = 0; k < a.size(); ++k) apart += (a[k] - b[k]).norm() / double(a.size());
  EXPECT_GT(apart, 0.05) << "two seeds, mean joint distance (m)";
  EXPECT_GT(cost(a), 0.3 * cost(real)) << cost(a) << " against a real walk's " << cost(real);
  EXPECT_LT(cost(a), 3 * cost(real)) << cost(a) << " against a real walk's " << cost(real);
  EXPECT_LT(cost(c), cost(a) / 3) << cost(c) << " against the sampler's " << cost(a);
}

TEST(Fit2d, PerFrameCamerasFollowTheCameraOfEachFrame) {
  const nrmf::Model model = nrmf::load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const nrmf::FieldSet fields = nrmf::cpu_field_set(model);
  const nrmf::Motion m = nrmf::synthetic_walk(30);
  const std::vector<Eigen::Vector3d> truth = m.joint_positions(), init = noisy_walk(m, 5);
  Camera cam;
  cam.t = Eigen::Vector3d(0.0, -0.9, 5.0);
  // The same camera on every frame is the fixed camera.
  auto keypoints = [&](const std::vector<Camera>& cams) {
    std::vector<double> kp;
    for (size_t k = 0; k < truth.size(); ++k) {
      const Eigen::Vector2d uv = cams[k / kCanonicalJoints].project(truth[k]);
      kp.insert(kp.end(), {uv.x(), uv.y(), 1.0});
    }
    return kp;
  };
  Fit2dOptions f;
  f.iterations = 30;
  f.priors.use = Priors::none();
  const std::vector<double> kp_fixed = keypoints(std::vector<Camera>(size_t(m.frames), cam));
  const TaskResult fixed = fit2d(model, fields, cam, kp_fixed, init, m.frames, f);
  Fit2dOptions same = f;
  same.frame_cameras.assign(size_t(m.frames), cam);
  EXPECT_EQ(fit2d(model, fields, cam, kp_fixed, init, m.frames, same).joints, fixed.joints);
  // A camera that pans and moves: fitted with its per-frame poses, the fit is as close as the fixed
  // camera's; taken for the first frame's camera throughout, it is not.
  std::vector<Camera> moving;
  for (int t = 0; t < m.frames; ++t) {
    Camera c = cam;
    c.R = Eigen::AngleAxisd(0.02 * t, Eigen::Vector3d::UnitY()).toRotationMatrix();
    c.t = Eigen::Vector3d(0.03 * t, -0.9, 5.0);
    moving.push_back(c);
  }
  const std::vector<double> kp_moving = keypoints(moving);
  Fit2dOptions per = f;
  per.frame_cameras = moving;
  const double err_fixed = report::mpjpe_mm(fixed.joints, truth);
  const double err_per = report::mpjpe_mm(fit2d(model, fields, moving[0], kp_moving, init, m.frames, per).joints, truth);
  const double err_wrong = report::mpjpe_mm(fit2d(model, fields, moving[0], kp_moving, init, m.frames, f).joints, truth);
  EXPECT_LT(err_per, 1.2 * err_fixed + 1.0);
  EXPECT_GT(err_wrong, 1.5 * err_per);
  per.frame_cameras.pop_back();
  EXPECT_THROW(fit2d(model, fields, moving[0], kp_moving, init, m.frames, per), Error);
}
