// Fields on the host: noise models, target definitions against brute force, trainer
// determinism and resume, model file round trip and validation.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "host/model/model.hpp"
#include "host/priors/motion_library.hpp"
#include "host/priors/rotation_prior.hpp"
#include "host/training/task_states.hpp"
#include "host/training/train_model.hpp"
#include "host/training/score_matching.hpp"
#include "host/training/trajectory_training.hpp"
#include "host/training/window_denoiser_training.hpp"
#include "host/priors/window_prior.hpp"
#include "host/io/hdf5_file.hpp"
#include "host/motion/states.hpp"
#include "host/motion/synthetic.hpp"
#include "kernels/error.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "random_net.hpp"
#include "walk_trials.hpp"
#include "test_support.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

// A small data manifold: random poses and motions.
FieldData toy_data(long n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 0.4);
  FieldData d;
  d.n = n;
  for (long i = 0; i < n * kModelledJoints; ++i) {
    d.theta.push_back(so3::canonical_hemisphere(so3::exp_quat(Vector3d(g(rng), g(rng), g(rng)))));
    d.omega.emplace_back(g(rng) * 5, g(rng) * 5, g(rng) * 5);
    d.acc.emplace_back(g(rng) * 50, g(rng) * 50, g(rng) * 50);
  }
  d.omega_spread = 0.2;
  d.acc_spread = 0.05;
  return d;
}

mlp::FieldNet small_net(FieldKind k, uint64_t seed) {
  mlp::FieldNetSpec s;
  s.parents = mlp::modelled_parents();
  s.in_dim = field_in_dim(k);
  s.dec_hidden = {32, 16};
  return mlp::FieldNet::create(s, seed);
}

}  // namespace

TEST(FieldNoise, FixedBudgetIsTheMeanPerJointAngle) {
  const FieldData d = toy_data(50, 1);
  NoiseConfig c;
  c.fixed_budget = true;
  c.pose_sigmas = {0.3};
  const SampleSet s = make_noisy_samples(d, FieldKind::Pose, 40, c, 2);
  for (long i = 0; i < s.n; ++i) {
    double mean = 0;
    for (int j = 0; j < kModelledJoints; ++j)
      mean += 2 * so3::geodesic_distance(s.theta[size_t(i) * kModelledJoints + j], d.theta[size_t(s.source[i]) * kModelledJoints + j]);
    EXPECT_NEAR(mean / kModelledJoints, 0.3, 1e-9);
  }
  // The same seed gives the same samples.
  const SampleSet t = make_noisy_samples(d, FieldKind::Pose, 40, c, 2);
  EXPECT_EQ(t.source, s.source);
  EXPECT_EQ(t.theta[77].x, s.theta[77].x);
}

TEST(FieldTargets, CandidateSearchMatchesBruteForceWhenItSeesEverything) {
  const FieldData d = toy_data(300, 3);
  for (int k = 0; k < 3; ++k) {
    NoiseConfig c;
    c.candidates = 300;  // all rows: the candidate path must then equal the definition exactly
    c.neighbours = 8;
    SampleSet s = make_noisy_samples(d, FieldKind(k), 50, c, 4);
    const TargetFinder f(d, FieldKind(k), c);
    f.compute(s);
    for (long i = 0; i < s.n; ++i) EXPECT_NEAR(s.target[i], f.exact(s, i), 1e-6) << field_name(FieldKind(k));
  }
}

TEST(FieldTargets, PoseTargetIsNearestDataDistance) {
  const FieldData d = toy_data(200, 5);
  NoiseConfig c;
  SampleSet s = make_noisy_samples(d, FieldKind::Pose, 30, c, 6);
  s.source_in_data = false;
  TargetFinder(d, FieldKind::Pose, c).compute(s);
  for (long i = 0; i < s.n; ++i) {
    double best = 1e9;
    for (long r = 0; r < d.n; ++r) best = std::min(best, pose_distance21(&s.theta[size_t(i) * 21], &d.theta[size_t(r) * 21]));
    EXPECT_LE(s.target[i], best + 1e-6);
    EXPECT_NEAR(s.target[i], best, 1e-6);  // 64 candidates of 200 random poses find the nearest
  }
  // A sample equal to a data row has target 0.
  SampleSet z = make_noisy_samples(d, FieldKind::Pose, 1, c, 7);
  std::copy_n(&d.theta[0], 21, z.theta.begin());
  TargetFinder(d, FieldKind::Pose, c).compute(z);
  EXPECT_NEAR(z.target[0], 0.0, 1e-6);
}

TEST(FieldTargets, VelocityTargetUsesTheNearestConditioningStates) {
  const FieldData d = toy_data(100, 8);
  NoiseConfig c;
  c.neighbours = 5;
  SampleSet s = make_noisy_samples(d, FieldKind::Velocity, 10, c, 9);
  s.source_in_data = false;
  TargetFinder(d, FieldKind::Velocity, c).compute(s);
  for (long i = 0; i < s.n; ++i) {
    std::vector<std::pair<double, long>> by_pose;
    for (long r = 0; r < d.n; ++r) by_pose.emplace_back(pose_distance21(&s.theta[size_t(i) * 21], &d.theta[size_t(r) * 21]), r);
    std::sort(by_pose.begin(), by_pose.end());
    double best = 1e9;
    for (int k = 0; k < 5; ++k)
      best = std::min(best, motion_distance21(&s.omega[size_t(i) * 21], &d.omega[size_t(by_pose[k].second) * 21], 30.0));
    EXPECT_NEAR(s.target[i], best, 1e-6);
  }
}

// Task states (hard negatives) are read as they were written, put in the w >= 0 hemisphere, and
// their targets are the definition's by brute force: no source row helps them.
TEST(TaskStates, BecomeSamplesWhoseTargetsAreTheExactDistances) {
  const FieldData d = toy_data(120, 21);
  const FieldData mined = toy_data(15, 22);
  namespace fs = std::filesystem;
  const fs::path dir = test::scratch("task_states");
  const std::string path = (dir / "mined.h5").string();
  auto write = [&](const std::string& p, long n, int qwidth, double poison, double qscale) {
    std::vector<double> q, w, a;
    for (long i = 0; i < n * 21; ++i) {
      const Quatd r = i == 5 ? mined.theta[i].negated() : mined.theta[i];
      for (double c : {r.w, r.x, r.y, r.z}) q.push_back(c * qscale);
      for (int k = 0; k < 3; ++k) w.push_back(mined.omega[i][k]), a.push_back(mined.acc[i][k]);
    }
    q.resize(size_t(n) * 21 * qwidth);
    w[7] = poison;
    h5::File h = h5::File::create(p);
    h.write("/theta", q, {n, 21, qwidth});
    h.write("/omega", w, {n, 21, 3});
    h.write("/acc", a, {n, 21, 3});
  };
  write(path, 15, 4, mined.omega[2][1], 1.0);
  const TaskStates t = read_task_states(path);
  ASSERT_EQ(t.n, 15);
  EXPECT_NEAR(t.theta[5].w, mined.theta[5].w, 1e-12) << "a quaternion given in the other hemisphere is canonicalised";
  EXPECT_NEAR(t.omega[2][1], mined.omega[2][1], 1e-12);
  EXPECT_NEAR(t.acc[20][2], mined.acc[20][2], 1e-12);
  NoiseConfig c;
  c.candidates = 120;
  c.neighbours = 6;
  for (int k = 0; k < 3; ++k) {
    SampleSet s = task_state_samples(t, FieldKind(k));
    EXPECT_FALSE(s.source_in_data);
    EXPECT_EQ(s.scale[3], kTaskStateScale);
    const TargetFinder f(d, FieldKind(k), c);
    f.compute(s);
    for (long i = 0; i < s.n; ++i) {
      EXPECT_NEAR(s.target[i], f.exact(s, i), 1e-6) << field_name(FieldKind(k));
      EXPECT_GT(s.target[i], 0.0f) << "random states lie off the toy data";
    }
  }
  TaskStates both = t;
  append_task_states(both, t);
  EXPECT_EQ(both.n, 30);
  EXPECT_EQ(both.acc.size(), size_t(30 * 21));

  const std::string bad = (dir / "bad.h5").string();
  auto refused = [&](const std::string& what) {
    try {
      read_task_states(bad);
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(what), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos);
      return;
    }
    ADD_FAILURE() << "accepted a file with " << what;
  };
  write(bad, 15, 3, 0.0, 1.0);
  refused("'/theta' must have shape (n, 21, 4)");
  write(bad, 15, 4, std::nan(""), 1.0);
  refused("non-finite");
  write(bad, 15, 4, 0.0, 1.1);
  refused("not unit");
  fs::remove(bad);
  refused("no such task-state file");
  fs::remove_all(dir);
}

TEST(Trainer, LearnsDeterministicallyAndResumesExactly) {
  const FieldData d = toy_data(400, 10);
  NoiseConfig c;
  SampleSet s = make_noisy_samples(d, FieldKind::Pose, 2000, c, 11);
  TargetFinder(d, FieldKind::Pose, c).compute(s);
  const auto x = sample_features(s, 30.0);
  const auto clean = data_features(d, FieldKind::Pose);
  TrainConfig cfg;
  cfg.steps = 120;
  cfg.batch_noisy = cfg.batch_clean = 64;
  cfg.warmup = 10;
  cfg.seed = 3;
  auto run = [&](int steps, const std::string& ckpt, bool resume) {
    mlp::FieldNet n = small_net(FieldKind::Pose, 1);
    set_normalisation(n, x, s.n);
    TrainConfig c2 = cfg;
    c2.checkpoint = ckpt;
    c2.checkpoint_every = 30;
    c2.resume = resume;
    if (steps < cfg.steps) {
      // Stop early: the same schedule, cut short (a run that was interrupted).
      c2.steps = cfg.steps;
      int done = 0;
      try {
        train_field(n, x, s.target, clean, c2, [&](int step, int, double, double) {
          done = step;
          if (step == steps) throw std::runtime_error("interrupt");
        });
      } catch (const std::runtime_error&) {
      }
      EXPECT_EQ(done, steps);
      return n;
    }
    train_field(n, x, s.target, clean, c2, nullptr);
    return n;
  };
  const auto dir = test::scratch("trainer");
  const mlp::FieldNet a = run(cfg.steps, "", false);
  const mlp::FieldNet b = run(cfg.steps, "", false);
  EXPECT_EQ(a.params, b.params);
  run(60, (dir / "c.h5").string(), false);  // interrupted after the checkpoint at step 60
  const mlp::FieldNet r = run(cfg.steps, (dir / "c.h5").string(), true);
  EXPECT_EQ(r.params, a.params);

  // And it learned: L1 to the targets drops well below that of the untrained net.
  auto l1 = [&](const mlp::FieldNet& n) {
    std::vector<float> f(s.n);
    mlp::make_fast_evaluator(n)->forward(x.data(), int(s.n), f.data());
    double e = 0;
    for (long i = 0; i < s.n; ++i) e += std::abs(f[i] - s.target[i]);
    return e / s.n;
  };
  mlp::FieldNet fresh = small_net(FieldKind::Pose, 1);
  set_normalisation(fresh, x, s.n);
  EXPECT_LT(l1(a), 0.5 * l1(fresh));
  std::filesystem::remove_all(dir);
}

// The target cache key and the model's provenance list every data file (1,045 today);
// at 5,000 files they are about 600 KB, far beyond the 64 KB an HDF5 compact attribute holds.
namespace {
nlohmann::json many_files(int n) {
  nlohmann::json files = nlohmann::json::array();
  for (int i = 0; i < n; ++i)
    files.push_back({{"file", "../shared/data/bandai_namco_2/dataset-2_walk_normal_" + std::to_string(i) + ".bvh"},
                     {"fnv1a64", "0123456789abcdef"},
                     {"split", i % 8 ? "train" : "validation"}});
  return files;
}
}  // namespace

TEST(ModelFile, CacheKeysAndProvenanceHoldFiveThousandFiles) {
  const auto dir = test::scratch("many_files");
  const std::string key = nlohmann::json({{"files", many_files(5000)}, {"field", 1}}).dump();
  ASSERT_GT(key.size(), size_t(500000));
  {
    h5::File h = h5::File::create((dir / "cache.h5").string());
    h.create_group("/velocity");
    h.set_attr("/velocity", "key", key);
    h.set_attr("/velocity", "key", key + "x");  // replacing a large attribute works too
  }
  EXPECT_EQ(h5::File::open((dir / "cache.h5").string()).attr_string("/velocity", "key"), key + "x");
  Model m;
  for (int k = 0; k < 3; ++k) m.fields[k] = small_net(FieldKind(k), 40 + k);
  m.provenance = {{"files", many_files(5000)}};
  save_model(m, (dir / "m.h5").string());
  const Model l = load_model((dir / "m.h5").string());
  EXPECT_EQ(l.provenance["files"].size(), 5000u);
  EXPECT_EQ(l.provenance, m.provenance);
  std::filesystem::remove_all(dir);
}

namespace {

// Four training states, one per angle a of -0.2, 0, 0.2, 0.4 rad, modelled joint m at rotation(m, a).
StateSet four_states(const std::function<Quatd(int, double)>& rotation) {
  StateSet s;
  s.rows = 4;
  for (double a : {-0.2, 0.0, 0.2, 0.4})
    for (int m = 0; m < kModelledJoints; ++m) {
      const Quatd q = rotation(m, a);
      s.theta.insert(s.theta.end(), {q.w, q.x, q.y, q.z});
    }
  return s;
}

}  // namespace

// Rotations about x by -0.2, 0, 0.2, 0.4 rad: the chordal mean turns by 0.1 about x, the
// covariance holds their variance 0.05 on x and only the floor on y and z.
TEST(RotationPrior, EstimatesMeanAndCovarianceOfTheStates) {
  const StateSet s = four_states([](int m, double a) { return m == 3 ? so3::exp_quat(Vector3d(a, 0, 0)) : Quatd::identity(); });
  const double floor = 0.05;
  const RotationPrior p = estimate_rotation_prior(s, 0.0, floor);
  EXPECT_LT(so3::geodesic_distance(p.mean[4], so3::exp_quat(Vector3d(0.1, 0, 0))), 1e-12);
  EXPECT_NEAR(p.covariance[4](0, 0), 0.05 + floor * floor, 1e-12);
  EXPECT_NEAR(p.covariance[4](1, 1), floor * floor, 1e-12);
  EXPECT_NEAR(p.covariance[4](0, 1), 0.0, 1e-12);
  EXPECT_LT(so3::geodesic_distance(p.mean[7], Quatd::identity()), 1e-12);
  EXPECT_NEAR(p.covariance[7](0, 0), floor * floor, 1e-12);
  EXPECT_FALSE(p.joint()) << "correlation 0: independent joints";
  EXPECT_THROW(estimate_rotation_prior(StateSet{}), Error);
}

// Modelled joint 3 turns about x by a while joint 6 turns about y by -a: the joint covariance's
// block between them holds -var(a) on (x, y), scaled by the correlation, its diagonal blocks are
// the per-joint covariances, and the whitening inverts it.
TEST(RotationPrior, JointCovarianceHoldsTheCorrelationsBetweenJoints) {
  const StateSet s = four_states([](int m, double a) {
    return m == 3 ? so3::exp_quat(Vector3d(a, 0, 0)) : m == 6 ? so3::exp_quat(Vector3d(0, -a, 0)) : Quatd::identity();
  });
  const double floor = 0.05, rho = 0.5;
  const RotationPrior p = estimate_rotation_prior(s, rho, floor);
  ASSERT_TRUE(p.joint());
  const Eigen::MatrixXd& C = p.joint_covariance;
  ASSERT_EQ(C.rows(), 3 * kModelledJoints);
  // Joint 3's residuals about the mean (a turn of 0.1) are -0.3, -0.1, 0.1, 0.3 about x (variance
  // 0.05), joint 6's the same with the sign flipped about y.
  EXPECT_NEAR(C(9, 18 + 1), -rho * 0.05, 1e-9);
  EXPECT_NEAR(C(18 + 1, 9), -rho * 0.05, 1e-9);
  for (int m : {3, 6, 0}) EXPECT_LT((C.block<3, 3>(3 * m, 3 * m) - p.covariance[size_t(m + 1)]).norm(), 1e-9) << m;
  EXPECT_NEAR(C(0, 3), 0.0, 1e-12);
  const Eigen::MatrixXd W = p.joint_whiten;
  EXPECT_LT((W.transpose() * W * C - Eigen::MatrixXd::Identity(C.rows(), C.cols())).norm(), 1e-8);
}

// Two synthetic walks as trials: the estimate is the mean and covariance of their canonical
// windows (checked against the windows themselves), validation trials and windows over frozen
// frames stay out, and the prior round-trips through the model file.
TEST(WindowPrior, EstimatesTheWindowsGaussianAndRoundTrips) {
  std::vector<Trial> trials = test::walk_trials({40, 50, 60});
  trials[2].part = Part::Tune;
  trials[1].frozen[20] = true;  // frames 16..20 start the 5 windows that hold it
  const int L = 5, rank = 6;
  long used = 0;
  const WindowPrior p = estimate_window_prior(trials, false, L, rank, 1, &used);
  EXPECT_EQ(used, (40 - L + 1) + (50 - L + 1 - 5));
  long with_validation = 0;
  estimate_window_prior(trials, true, L, rank, 1, &with_validation);
  EXPECT_EQ(with_validation, used + (60 - L + 1));
  std::vector<Eigen::VectorXd> z;
  for (size_t k = 0; k < 2; ++k) {
    const auto pos = trials[k].imported.motion.joint_positions();
    for (const WindowFrame& f : window_frames(p, pos.data(), trials[k].imported.motion.frames, 1))
      if (k == 0 || f.start + L <= 20 || f.start > 20) z.push_back(window_coordinates(p, f, pos.data()));
  }
  ASSERT_EQ(long(z.size()), used);
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(p.dimension());
  for (const auto& x : z) mean += x / double(z.size());
  EXPECT_LT((mean - p.mean).cwiseAbs().maxCoeff(), 1e-9);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(p.dimension(), p.dimension());
  for (const auto& x : z) C += (x - mean) * (x - mean).transpose() / double(z.size() - 1);
  EXPECT_LT((p.basis.transpose() * p.basis - Eigen::MatrixXd::Identity(rank, rank)).norm(), 1e-9);
  for (int k = 0; k < rank; ++k) {
    EXPECT_NEAR(p.basis.col(k).dot(C * p.basis.col(k)), p.variance[k], 1e-9 * p.variance[0]) << k;
    if (k > 0) {
      EXPECT_LE(p.variance[k], p.variance[k - 1]);
    }
  }
  EXPECT_NEAR(p.variance.sum() + p.residual_variance * (p.dimension() - rank), C.trace(), 1e-9 * C.trace());
  EXPECT_TRUE(estimate_window_prior(trials, false, L, 200, 1).empty()) << "more rank than windows: no prior";
  EXPECT_THROW(estimate_window_prior(trials, false, L, 5 * 66, 1), Error) << "a rank as large as the dimension";

  Model m;
  for (int k = 0; k < 3; ++k) m.fields[k] = small_net(FieldKind(k), 30 + k);
  m.window_prior = p;
  const auto dir = test::scratch("window_prior");
  save_model(m, (dir / "w.h5").string());
  const Model l = load_model((dir / "w.h5").string());
  ASSERT_EQ(l.window_prior.length, L);
  EXPECT_EQ(l.window_prior.basis, p.basis);
  EXPECT_EQ(l.window_prior.mean, p.mean);
  EXPECT_EQ(l.window_prior.residual_variance, p.residual_variance);
  m.window_prior.basis.col(1) = m.window_prior.basis.col(0);
  save_model(m, (dir / "bad.h5").string());
  EXPECT_THROW(load_model((dir / "bad.h5").string()), Error) << "a basis that is not orthonormal";
}

// The motion library keeps every position to half a millimetre (a 70 m walk is cut into pieces
// the int16 steps can hold), round-trips through a model file read on first use (deflated, read
// in parallel chunks: more than one 4,096-frame chunk here), and refuses inconsistent groups.
TEST(MotionLibrary, KeepsPositionsToTheMillimetreAndRoundTrips) {
  const Motion walk = synthetic_walk(5000);
  MotionClips clips = {walk.joint_positions(), synthetic_walk(40).joint_positions()};
  for (size_t k = 0; k < clips[0].size(); ++k) clips[0][k] += Vector3d(0.014 * double(k / 22), 0, -1.0);  // 70 m along x
  const MotionLibrary lib(clips, 2);
  ASSERT_GE(lib.clips(), 3) << "the 70 m clip is cut into pieces";
  auto worst_error = [&](const MotionLibrary& l) {
    double worst = 0;
    size_t at = 0;
    int frames = 0;
    for (int c = 0; c < l.clips(); ++c) {
      std::vector<Vector3d> p(size_t(l.frames(c)) * 22);
      l.decode(c, 0, l.frames(c), p.data());
      frames += l.frames(c);
      for (size_t k = 0; k < p.size(); ++k, ++at) {
        const size_t clip = at < clips[0].size() ? 0 : 1, i = clip == 0 ? at : at - clips[0].size();
        worst = std::max(worst, (p[k] - clips[clip][i]).cwiseAbs().maxCoeff());
      }
    }
    EXPECT_EQ(frames, 5040);
    return worst;
  };
  EXPECT_LE(worst_error(lib), 0.5e-3 + 1e-12);
  EXPECT_EQ(lib.total_frames(), 5040);
  Model m;
  for (int k = 0; k < 3; ++k) m.fields[k] = small_net(FieldKind(k), 40 + k);
  m.motion_library = std::make_shared<MotionLibrary>(clips);
  const auto dir = test::scratch("motion_library");
  const std::string path = (dir / "m.h5").string();
  save_model(m, path);
  const Model l = load_model(path);
  ASSERT_TRUE(l.motion_library);
  EXPECT_EQ(l.motion_library->clips(), lib.clips());
  EXPECT_LE(worst_error(*l.motion_library), 0.5e-3 + 1e-12);
  EXPECT_FALSE(load_model(path).motion_library->windows(10, 30).at.empty());
  // A model saved again from a loaded one keeps its library.
  save_model(l, (dir / "again.h5").string());
  EXPECT_LE(worst_error(*load_model((dir / "again.h5").string()).motion_library), 0.5e-3 + 1e-12);
  EXPECT_THROW(MotionLibrary({std::vector<Vector3d>(21)}), Error) << "not whole frames";
  EXPECT_THROW(MotionLibrary({std::vector<Vector3d>(22, Vector3d(0, std::nan(""), 0))}), Error);
  // Groups that do not hold together are refused on first use, naming the file.
  m.motion_library.reset();
  for (int fault = 0; fault < 4; ++fault) {
    const std::string bad = (dir / ("bad" + std::to_string(fault) + ".h5")).string();
    save_model(m, bad);
    {
      h5::File h = h5::File::open_rw(bad);
      h.create_group("/motion_library");
      h.write("/motion_library/frames", std::vector<int64_t>{2, fault == 1 ? 2 : 1}, {2});
      h.write("/motion_library/centre", std::vector<double>(fault == 2 ? 3 : 6, fault == 3 ? std::nan("") : 0.0), {fault == 2 ? 1 : 2, 3});
      h.write_compressed("/motion_library/positions", std::vector<int16_t>(3 * 66, 7), {3, 22, 3});
      h.set_attr("/motion_library", "unit", fault == 0 ? -1.0 : 1e-3);
    }
    const Model b = load_model(bad);
    ASSERT_TRUE(b.motion_library);
    try {
      b.motion_library->clips();
      ADD_FAILURE() << "fault " << fault << " was not refused";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(ModelFile, RoundTripsAndRejectsBadFiles) {
  Model m;
  for (int k = 0; k < 3; ++k) {
    m.fields[k] = small_net(FieldKind(k), 20 + k);
    m.fields[k].input_mean[3] = 0.25f;
  }
  m.provenance = {{"seed", 5}};
  const auto dir = test::scratch("model");
  const std::string path = (dir / "m.h5").string();
  save_model(m, path);
  const Model l = load_model(path);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(l.fields[k].params, m.fields[k].params);
    EXPECT_TRUE(l.fields[k].spec == m.fields[k].spec);
    EXPECT_EQ(l.fields[k].input_mean, m.fields[k].input_mean);
  }
  EXPECT_EQ(l.provenance["seed"], 5);
  EXPECT_TRUE(l.rotation_prior.empty()) << "a model without /rotation_prior loads without one";
  // The rotation prior round-trips; a covariance that is not positive definite is refused.
  {
    Model with = m;
    for (int j = 1; j < kCanonicalJoints; ++j) {
      with.rotation_prior.mean[size_t(j)] = so3::exp_quat(Eigen::Vector3d(0.01 * j, -0.2, 0.1));
      with.rotation_prior.covariance[size_t(j)] = Eigen::Vector3d(0.01, 0.02, 0.3 + 0.001 * j).asDiagonal();
    }
    ASSERT_TRUE(with.rotation_prior.update_whitening());
    save_model(with, (dir / "prior.h5").string());
    const Model lp = load_model((dir / "prior.h5").string());
    for (int j = 1; j < kCanonicalJoints; ++j) {
      EXPECT_LT(so3::geodesic_distance(lp.rotation_prior.mean[size_t(j)], with.rotation_prior.mean[size_t(j)]), 1e-12);
      EXPECT_LT((lp.rotation_prior.whiten[size_t(j)] - with.rotation_prior.whiten[size_t(j)]).norm(), 1e-9);
    }
    // The joint covariance round-trips too; an indefinite or asymmetric one is refused.
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(3 * kModelledJoints, 3 * kModelledJoints);
    for (int m = 0; m < kModelledJoints; ++m) C.block<3, 3>(3 * m, 3 * m) = with.rotation_prior.covariance[size_t(m + 1)];
    C(2, 7) = C(7, 2) = 0.004;
    with.rotation_prior.joint_covariance = C;
    ASSERT_TRUE(with.rotation_prior.update_whitening());
    ASSERT_TRUE(with.rotation_prior.joint());
    save_model(with, (dir / "joint.h5").string());
    const Model lj = load_model((dir / "joint.h5").string());
    ASSERT_TRUE(lj.rotation_prior.joint());
    EXPECT_LT((lj.rotation_prior.joint_whiten - with.rotation_prior.joint_whiten).norm(), 1e-9);
    for (const double c27 : {1.0, 0.0}) {  // 1: indefinite; 0 on one side only: asymmetric
      Model bad = with;
      bad.rotation_prior.joint_covariance(2, 7) = c27;
      if (c27 > 0) bad.rotation_prior.joint_covariance(7, 2) = c27;
      save_model(bad, (dir / "bad_joint.h5").string());
      EXPECT_THROW(load_model((dir / "bad_joint.h5").string()), Error) << c27;
    }
    with.rotation_prior.joint_covariance.resize(0, 0);
    with.rotation_prior.covariance[5](2, 2) = -1;
    save_model(with, (dir / "indefinite.h5").string());
    EXPECT_THROW(load_model((dir / "indefinite.h5").string()), Error);
  }
  // Wrong-sized layer, a NaN weight, and files that are not models.
  {
    Model bad = m;
    bad.fields[1].params[bad.fields[1].dec[0].w] = std::nanf("");
    save_model(bad, (dir / "nan.h5").string());
    EXPECT_THROW(load_model((dir / "nan.h5").string()), Error);
  }
  {
    h5::File h = h5::File::create((dir / "other.h5").string());
    h.set_attr("/", "format", "something-else");
  }
  EXPECT_THROW(load_model((dir / "other.h5").string()), Error);
  EXPECT_THROW(load_model((dir / "missing.h5").string()), Error);
  std::filesystem::remove_all(dir);
}

// The trajectory field learns the noise's own distance: after a short run on three walks (and
// their mirrors) its value grows with the noise's scale and sits near it, training is
// deterministic for a seed, windows longer than every training trial give no field, and the
// field round-trips through a model file, which refuses one that does not take windows of the
// skeleton.
TEST(TrajectoryField, LearnsTheNoiseDistanceAndRoundTrips) {
  std::vector<Trial> trials = test::walk_trials({40, 50, 60});
  trials[2].part = Part::Tune;
  TrajectoryTrainOptions o;
  o.length = 5;
  o.train.steps = 400;
  o.train.batch_noisy = o.train.batch_clean = 128;
  o.train.warmup = 20;
  o.sigma_min = 0.005, o.sigma_max = 0.1;
  TrajectoryTrainReport report;
  const TrajectoryField f = train_trajectory_field(trials, false, o, &report, nullptr);
  EXPECT_EQ(report.windows, 2 * ((40 - 5 + 1) + (50 - 5 + 1))) << "every window of the training trials and its mirror";
  ASSERT_EQ(f.length, 5);
  const TrajectoryField again = train_trajectory_field(trials, false, o, nullptr, nullptr);
  EXPECT_EQ(again.net.params, f.net.params) << "deterministic for a seed";
  TrajectoryTrainOptions too_long = o;
  too_long.length = 51;  // past both training walks; the 60-frame one is held out
  TrajectoryTrainReport none;
  EXPECT_TRUE(train_trajectory_field(trials, false, too_long, &none, nullptr).empty()) << "no window: no field";
  EXPECT_EQ(none.windows, 0);

  auto eval = mlp::make_fast_evaluator(f.net);
  const Motion& m = trials[2].imported.motion;  // a walk it did not train on
  const auto pos = m.joint_positions();
  const auto windows = trajectory_windows(f, pos.data(), m.frames, 3);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0, 1);
  auto mean_f = [&](double sigma) {
    const int D = f.dimension();
    std::vector<float> x(windows.size() * size_t(D)), out(windows.size());
    for (size_t k = 0; k < windows.size(); ++k) {
      trajectory_features(5, f.joints(), windows[k], pos.data(), &x[k * D]);
      for (int e = 0; e < D; ++e) x[k * D + e] += float(sigma * g(rng));
    }
    eval->forward(x.data(), int(windows.size()), out.data());
    double s = 0;
    for (float v : out) s += v;
    return s / double(out.size());
  };
  const double clean = mean_f(0), small = mean_f(0.01), large = mean_f(0.05);
  EXPECT_LT(clean, small);
  EXPECT_LT(small, large);
  EXPECT_NEAR(large, 0.05, 0.025) << "the 5 cm noise's RMS";
  EXPECT_LT(clean, 0.01);

  Model model;
  for (int k = 0; k < 3; ++k) model.fields[k] = small_net(FieldKind(k), 40 + k);
  model.trajectory = f;
  const auto dir = test::scratch("trajectory_field");
  save_model(model, (dir / "t.h5").string());
  const Model l = load_model((dir / "t.h5").string());
  ASSERT_EQ(l.trajectory.length, 5);
  EXPECT_EQ(l.trajectory.net.params, f.net.params);
  {
    h5::File h = h5::File::open_rw((dir / "t.h5").string());
    h.set_attr("/trajectory_field", "length", 6.0);
  }
  EXPECT_THROW(load_model((dir / "t.h5").string()), Error) << "a length its inputs do not hold";
}

// The window denoiser: a fresh one is the window prior's Wiener filter (also against the clip
// filter's own), its loss gradient is the loss's derivative, and trained on walks it denoises a
// held-out walk better than the Wiener filter, deterministically, and survives the model file.
TEST(WindowDenoiser, StartsAsTheWienerFilterLearnsBeyondItAndRoundTrips) {
  std::vector<Trial> trials = test::walk_trials({40, 50, 60});
  trials[2].part = Part::Tune;
  const WindowPrior prior = estimate_window_prior(trials, false, 5, 6, 1);
  ASSERT_FALSE(prior.empty());
  const Motion& held = trials[2].imported.motion;
  const auto pos = held.joint_positions();
  const auto windows = window_frames(prior, pos.data(), held.frames, 2);
  const int D = prior.dimension();
  Eigen::MatrixXf Z0(D, Eigen::Index(windows.size()));
  for (size_t k = 0; k < windows.size(); ++k) Z0.col(Eigen::Index(k)) = window_coordinates(prior, windows[k], pos.data()).cast<float>();
  std::mt19937_64 rng(3);
  std::normal_distribution<float> g(0, 1);
  const float sigma = 0.03f;
  Eigen::MatrixXf Z = Z0;
  for (Eigen::Index k = 0; k < Z.size(); ++k) Z.data()[k] += sigma * g(rng);
  const Eigen::VectorXf sig = Eigen::VectorXf::Constant(Z.cols(), sigma);

  WindowDenoiser fresh = make_window_denoiser(5, 22, 16, 2, 1);
  const Eigen::MatrixXf wiener = wiener_windows(prior, sig, Z);
  EXPECT_LT((denoise_windows(fresh, prior, sig, Z) - wiener).norm(), 1e-6f * wiener.norm()) << "zero output layer: the Wiener filter";
  {
    // One window of a 5-frame clip: the clip filter's Wiener filter of the same numbers.
    std::vector<Eigen::Vector3d> clip(pos.begin(), pos.begin() + 5 * 22), noisy = clip;
    for (auto& p : noisy) p += Eigen::Vector3d(g(rng), g(rng), g(rng)) * double(sigma);
    const auto a = window_prior_filter(prior, noisy, clip, 5, double(sigma) * sigma);
    const auto b = window_denoiser_filter(fresh, prior, noisy, clip, 5, sigma, 1);
    double worst = 0;
    for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (a[i] - b[i]).norm());
    EXPECT_LT(worst, 1e-5);
  }

  // The loss gradient against central differences, on a denoiser with non-zero weights.
  WindowDenoiser d = make_window_denoiser(5, 22, 8, 2, 2);
  for (size_t k = 0; k < d.params.size(); ++k) d.params[k] += 0.05f * std::sin(float(k));
  std::vector<float> grad;
  window_denoiser_loss(d, prior, Z0, Z, sig, &grad);
  const auto shape = d.shape();
  for (size_t at : {shape[0].w + 3, shape[0].b + 1, shape[1].w + 17, shape[2].w + 5, shape[2].b + 2}) {
    WindowDenoiser up = d, down = d;
    const float h = 1e-2f;
    up.params[at] += h, down.params[at] -= h;
    const double fd =
        (window_denoiser_loss(up, prior, Z0, Z, sig, nullptr) - window_denoiser_loss(down, prior, Z0, Z, sig, nullptr)) / (2 * h);
    EXPECT_NEAR(grad[at], fd, 2e-2 * std::abs(fd) + 1e-5) << "parameter " << at;
  }

  WindowDenoiserTrainOptions o;
  o.hidden = 32, o.layers = 2, o.steps = 300, o.batch = 64, o.stride = 1, o.sigma_min = 0.01, o.sigma_max = 0.1;
  WindowDenoiserTrainReport report;
  const WindowDenoiser trained = train_window_denoiser(trials, false, prior, o, &report, nullptr);
  EXPECT_EQ(report.windows, 2 * ((40 - 5 + 1) + (50 - 5 + 1))) << "every window of the training walks and its mirror";
  EXPECT_EQ(train_window_denoiser(trials, false, prior, o, nullptr, nullptr).params, trained.params) << "deterministic for a seed";
  const double e_wiener = (wiener - Z0).norm(), e_learned = (denoise_windows(trained, prior, sig, Z) - Z0).norm();
  EXPECT_LT(e_learned, 0.9 * e_wiener) << "the held-out walk's windows: learned " << e_learned << " against Wiener " << e_wiener;
  DenoiserPass kept;
  const Eigen::MatrixXf fast = denoise_windows(trained, prior, sig, Z), eigen = denoise_windows(trained, prior, sig, Z, &kept);
  EXPECT_LT((fast - eigen).norm(), 1e-5f * eigen.norm()) << "the fast path's tiles and Eigen's products";
  EXPECT_TRUE(train_window_denoiser(trials, false, WindowPrior{}, o, nullptr, nullptr).empty()) << "no window prior: no denoiser";

  Model model;
  for (int k = 0; k < 3; ++k) model.fields[k] = small_net(FieldKind(k), 50 + k);
  model.window_prior = prior;
  model.window_denoiser = trained;
  const auto dir = test::scratch("window_denoiser");
  save_model(model, (dir / "d.h5").string());
  const Model l = load_model((dir / "d.h5").string());
  EXPECT_EQ(l.window_denoiser.params, trained.params);
  EXPECT_EQ(l.window_denoiser.scale, trained.scale);
  EXPECT_EQ(l.window_denoiser.hidden, 32);
  {
    h5::File h = h5::File::open_rw((dir / "d.h5").string());
    h.set_attr("/window_denoiser", "hidden", 31.0);
  }
  EXPECT_THROW(load_model((dir / "d.h5").string()), Error) << "weights that do not fit the shape";
}

// Score matching's parameter gradient, a central difference of two parameter-gradient passes,
// against the double-precision loss differentiated by finite differences in the parameters.
TEST(ScoreMatching, ParameterGradientIsTheLossesDerivative) {
  const mlp::FieldNet net = test::random_trajectory_net(2, 21, 10.0f);
  const int D = net.spec.input_size(), rows = 3;
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 1);
  std::vector<float> x(size_t(rows) * D), delta(x.size()), sigma = {0.03f, 0.05f, 0.08f};
  for (int i = 0; i < rows; ++i)
    for (int k = 0; k < D; ++k) {
      delta[size_t(i) * D + k] = float(sigma[size_t(i)] * g(rng));
      x[size_t(i) * D + k] = float(0.3 * g(rng)) + delta[size_t(i) * D + k];
    }
  auto loss = [&](const std::vector<double>& p) {
    double l = 0;
    std::vector<double> xi(static_cast<size_t>(D)), dfdx(static_cast<size_t>(D));
    for (int i = 0; i < rows; ++i) {
      for (int k = 0; k < D; ++k) xi[size_t(k)] = x[size_t(i) * D + k];
      const double f = mlp::reference_value(net, p.data(), xi.data(), dfdx.data(), nullptr);
      const double s2 = double(sigma[size_t(i)]) * sigma[size_t(i)];
      for (int k = 0; k < D; ++k) {
        const double r = D * f * dfdx[size_t(k)] - delta[size_t(i) * D + k];
        l += r * r / (D * s2);
      }
    }
    return l;
  };
  auto eval = mlp::make_reference_evaluator(net);
  ScoreMatching sm;
  std::vector<double> p(net.params.begin(), net.params.end());
  const double l = sm.prepare(*eval, x.data(), delta.data(), sigma.data(), rows, D, 1.0, 5e-2);
  EXPECT_NEAR(l, loss(p), 1e-4 * l);
  std::vector<float> grad(net.param_count(), 0.0f);
  sm.add_gradient(*eval, 0, rows, grad.data());
  double norm = 0;
  for (float v : grad) norm = std::max(norm, double(std::abs(v)));
  ASSERT_GT(norm, 0);
  std::uniform_int_distribution<size_t> pick(0, p.size() - 1);
  double dot = 0, n_fd = 0, n_sm = 0;
  for (int t = 0; t < 40; ++t) {
    const size_t k = t < 5 ? p.size() - 1 - size_t(t) : pick(rng);  // the decoder's last layer, then anywhere
    const double keep = p[k], e = 1e-5;
    p[k] = keep + e;
    const double up = loss(p);
    p[k] = keep - e;
    const double down = loss(p);
    p[k] = keep;
    const double fd = (up - down) / (2 * e);
    // Each element to 1 % of the largest: the two passes' seeds are large and cancel in float.
    EXPECT_NEAR(grad[k], fd, 1e-2 * norm) << "parameter " << k;
    dot += fd * grad[k], n_fd += fd * fd, n_sm += double(grad[k]) * grad[k];
  }
  EXPECT_GT(dot / std::sqrt(n_fd * n_sm), 0.9999) << "the sampled gradient's direction";
  EXPECT_NEAR(std::sqrt(n_sm / n_fd), 1.0, 1e-3) << "and its length";
}
