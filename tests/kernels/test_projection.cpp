// RMF-Grad mechanics on analytic fields: the exact distance to one pose (and to one velocity),
// with exact gradients, so the projection must land on the target; the body-frame gradient
// against finite differences.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <random>

#include "kernels/error.hpp"
#include "kernels/projection/fibre.hpp"
#include "kernels/projection/fibre_prior_fit.hpp"
#include "kernels/projection/fibre_projection.hpp"
#include "kernels/projection/metric_projection.hpp"
#include "kernels/projection/rmf_grad.hpp"
#include "kernels/priors/window_prior.hpp"
#include "kernels/priors/window_prior_evaluator.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"
#include "random_net.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

constexpr int J = kModelledJoints;

// f(q) = mean_j arccos |<q_j, p_j>|: the pose distance to p, an exact distance field. With `only`
// set, the distance of that one modelled joint alone, whatever the others do: its zero set leaves
// every other joint free, so projections onto it differ in how far they move the body.
class PoseDistance final : public mlp::FieldEvaluator {
 public:
  explicit PoseDistance(std::vector<Quatd> p, int only = -1) : p_(std::move(p)), only_(only) {}
  const char* name() const override { return "analytic"; }
  void forward(const float* x, int batch, float* f) override { run(x, batch, f, nullptr); }
  void forward_grad(const float* x, int batch, float* f, float* g) override { run(x, batch, f, g); }
  void backward_params(const float*, int, const float*, float*, float*) override {}

 private:
  void run(const float* x, int batch, float* f, float* g) const {
    const int first = only_ < 0 ? 0 : only_, last = only_ < 0 ? J : only_ + 1, count = last - first;
    for (int i = 0; i < batch; ++i) {
      if (g) std::fill_n(g + size_t(i) * J * 4, J * 4, 0.0f);
      double s = 0;
      for (int j = first; j < last; ++j) {
        const float* q = x + (size_t(i) * J + j) * 4;
        const double d = q[0] * p_[j].w + q[1] * p_[j].x + q[2] * p_[j].y + q[3] * p_[j].z;
        const double c = std::min(1.0, std::abs(d));
        s += std::acos(c);
        if (g) {
          const double k = c < 1 - 1e-12 ? -(d < 0 ? -1.0 : 1.0) / std::sqrt(1 - c * c) / count : 0.0;
          float* gj = g + (size_t(i) * J + j) * 4;
          gj[0] = float(k * p_[j].w), gj[1] = float(k * p_[j].x), gj[2] = float(k * p_[j].y), gj[3] = float(k * p_[j].z);
        }
      }
      f[i] = float(s / count);
    }
  }
  std::vector<Quatd> p_;
  int only_;
};

// f(w | theta) = |w - target| / fps over all joints stacked (one Euclidean distance, ignoring the
// conditioning): the Newton step then shrinks f by exactly (1 - eta) per iteration.
class VelocityDistance final : public mlp::FieldEvaluator {
 public:
  explicit VelocityDistance(std::vector<Vector3d> t) : t_(std::move(t)) {}
  const char* name() const override { return "analytic"; }
  void forward(const float* x, int batch, float* f) override { run(x, batch, f, nullptr); }
  void forward_grad(const float* x, int batch, float* f, float* g) override { run(x, batch, f, g); }
  void backward_params(const float*, int, const float*, float*, float*) override {}

 private:
  void run(const float* x, int batch, float* f, float* g) const {
    for (int i = 0; i < batch; ++i) {
      std::vector<Vector3d> d(J);
      double s2 = 0;
      for (int j = 0; j < J; ++j) {
        const float* w = x + (size_t(i) * J + j) * 7 + 4;  // the feature is w / fps
        d[j] = Vector3d(w[0], w[1], w[2]) - t_[j] / 30.0;
        s2 += d[j].squaredNorm();
      }
      const double n = std::sqrt(s2);
      f[i] = float(n);
      if (g)
        for (int j = 0; j < J; ++j) {
          float* gj = g + (size_t(i) * J + j) * 7;
          for (int a = 0; a < 7; ++a) gj[a] = 0;
          for (int a = 0; a < 3; ++a) gj[4 + a] = float(n > 1e-12 ? d[j][a] / n : 0.0);
        }
    }
  }
  std::vector<Vector3d> t_;
};

std::vector<Quatd> random_pose(std::mt19937& rng, double s) {
  std::normal_distribution<double> n(0, s);
  std::vector<Quatd> q(J);
  for (auto& r : q) r = so3::canonical_hemisphere(so3::exp_quat(Vector3d(n(rng), n(rng), n(rng))));
  return q;
}

}  // namespace

TEST(Projection, BodyGradientMatchesFiniteDifference) {
  // f(q) = <c, q> for a fixed 4-vector c: the quaternion gradient is c.
  const Quatd c{0.3, -0.5, 0.2, 0.7};
  const Quatd q = so3::exp_quat(Vector3d(0.4, -0.2, 0.9));
  const Vector3d b = body_gradient(q, c);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const double fp = c.dot(so3::plus(q, Vector3d(Vector3d::Unit(k) * h)));
    const double fm = c.dot(so3::plus(q, Vector3d(Vector3d::Unit(k) * -h)));
    EXPECT_NEAR((fp - fm) / (2 * h), b[k], 1e-8);
  }
}

TEST(Projection, PosesLandOnAnExactDistanceField) {
  std::mt19937 rng(1);
  const std::vector<Quatd> target = random_pose(rng, 0.6);
  PoseDistance field(target);
  const int batch = 20;
  for (PoseStepRule rule : {PoseStepRule::Group, PoseStepRule::Nrdf}) {
    std::vector<Quatd> theta;
    std::vector<double> before;
    for (int i = 0; i < batch; ++i) {
      auto q = target;
      for (auto& r : q) r = so3::canonical_hemisphere(so3::plus(r, Vector3d(Vector3d::Random() * 0.3)));
      before.push_back(so3::pose_distance(q.data(), target.data(), J));
      theta.insert(theta.end(), q.begin(), q.end());
    }
    ProjectionOptions o;
    o.rule = rule;
    o.alpha = 0.9;
    o.max_iterations = 60;
    o.tolerance = 1e-4;
    const auto res = project_poses(field, theta.data(), batch, o);
    for (int i = 0; i < batch; ++i) {
      const double after = so3::pose_distance(&theta[size_t(i) * J], target.data(), J);
      EXPECT_LT(after, 0.05 * before[i]) << "sample " << i;
      EXPECT_LT(res[i].f_final, res[i].f_initial);
      EXPECT_NEAR(res[i].f_initial, before[i], 1e-5);
      EXPECT_GT(res[i].iterations, 0);
    }
  }
}

TEST(Projection, ReportsNonConvergenceAsAValue) {
  std::mt19937 rng(2);
  const std::vector<Quatd> target = random_pose(rng, 0.6);
  PoseDistance field(target);
  std::vector<Quatd> theta = random_pose(rng, 0.6);
  ProjectionOptions o;
  o.max_iterations = 1;
  o.tolerance = 1e-9;
  const auto res = project_poses(field, theta.data(), 1, o);
  EXPECT_FALSE(res[0].converged);
  EXPECT_EQ(res[0].iterations, 1);
}

// A step of size alpha f along the gradient overshoots an exact distance field when alpha is
// large. A sample whose last step raised f must end at the state before that step, so the f a
// projection returns never grows with its iteration budget, and it is the returned pose's f.
TEST(Projection, AStepThatRaisesTheFieldIsUndone) {
  std::mt19937 rng(4);
  const std::vector<Quatd> target = random_pose(rng, 0.6);
  PoseDistance field(target);
  const int batch = 16;
  std::vector<Quatd> start;
  for (int i = 0; i < batch; ++i) {
    auto q = target;
    for (auto& r : q) r = so3::canonical_hemisphere(so3::plus(r, Vector3d(Vector3d::Random() * 0.3)));
    start.insert(start.end(), q.begin(), q.end());
  }
  ProjectionOptions o;
  o.alpha = 5.0;  // each joint turns 5 f (2.5 f of half-angle): past its target when its own distance is below 1.25 f
  o.tolerance = 1e-9;
  std::vector<double> before(batch, 1e300);
  int raised = 0;
  for (int m = 0; m <= 12; ++m) {
    o.max_iterations = m;
    std::vector<Quatd> theta = start;
    const auto res = project_poses(field, theta.data(), batch, o);
    for (int i = 0; i < batch; ++i) {
      std::vector<float> x(size_t(J) * 4);
      float at = 0;
      field_features(FieldKind::Pose, &theta[size_t(i) * J], nullptr, nullptr, 1.0, x.data());
      field.forward(x.data(), 1, &at);
      EXPECT_NEAR(res[i].f_final, at, 1e-7) << "sample " << i << ": the reported f is not the returned pose's";
      EXPECT_LE(res[i].f_final, before[i] + 1e-7) << "sample " << i << ", " << m << " iterations: a larger budget ended higher";
      raised += res[i].f_final > before[i] + 1e-7;
      before[i] = res[i].f_final;
    }
  }
  EXPECT_EQ(raised, 0);
}

TEST(Projection, VelocitiesTakeNewtonStepsToTheSet) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 2.0);
  std::vector<Vector3d> target(J);
  for (auto& t : target) t = Vector3d(n(rng), n(rng), n(rng));
  VelocityDistance field(target);
  const std::vector<Quatd> theta = random_pose(rng, 0.3);
  std::vector<Vector3d> w(J);
  for (int j = 0; j < J; ++j) w[j] = target[j] + Vector3d(n(rng), n(rng), n(rng));
  ProjectionOptions o;
  o.max_iterations = 40;
  o.tolerance = 1e-5;
  const auto res = project_motion(field, FieldKind::Velocity, theta.data(), nullptr, w.data(), 1, 30.0, o);
  EXPECT_TRUE(res[0].converged) << res[0].f_final;
  double err2 = 0;
  for (int j = 0; j < J; ++j) err2 += (w[j] - target[j]).squaredNorm();
  EXPECT_LT(std::sqrt(err2) / 30.0, 1e-4);
  // Geometric decrease by (1 - eta) = 0.5 per iteration: about log2(f0 / tol) iterations.
  EXPECT_LE(res[0].iterations, int(std::ceil(std::log2(res[0].f_initial / o.tolerance))) + 2);
}

// The position-preserving projection: it lowers the pose field (never raises it)
// and leaves every joint position where it was (twists about single-child bones with the child
// turned back, leaves turned freely), while the rotations do change.
TEST(FibreProjection, LowersTheFieldAndKeepsEveryPosition) {
  const nrmf::Skeleton& body = nrmf::canonical_body();
  const auto net = nrmf::test::random_net(4, 21);
  auto pose = nrmf::mlp::make_fast_evaluator(net);
  const int T = 40, J = body.size();
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 0.6);
  std::vector<nrmf::Quatd> q(size_t(T) * J);
  std::vector<Eigen::Vector3d> root(size_t(T), Eigen::Vector3d(0, 1, 0));
  for (auto& r : q) r = nrmf::so3::canonical_hemisphere(nrmf::so3::exp_quat(Eigen::Vector3d(g(rng), g(rng), g(rng))));
  std::vector<Eigen::Vector3d> before(q.size()), after(q.size());
  nrmf::forward_kinematics(body, T, root.data(), q.data(), before.data());
  const auto q0 = q;
  const auto res = nrmf::project_poses_in_fibre(*pose, body, q.data(), T, nrmf::FibreProjectionOptions{});
  nrmf::forward_kinematics(body, T, root.data(), q.data(), after.data());
  double moved = 0, turned = 0;
  for (size_t i = 0; i < q.size(); ++i)
    moved = std::max(moved, (after[i] - before[i]).norm()), turned = std::max(turned, nrmf::so3::geodesic_distance(q[i], q0[i]));
  EXPECT_LT(moved, 1e-9) << "joint positions must not move";
  EXPECT_GT(turned, 0.05) << "the projection must turn something";
  // Backtracking never accepts a step that raises f; on a random network a few frames find no
  // lowering step within the halvings and stay.
  int lower = 0;
  for (const auto& r : res) {
    EXPECT_LE(r.f_final, r.f_initial);
    lower += r.f_final < r.f_initial;
  }
  EXPECT_GE(lower, 0.9 * T);
}

// The projection in the positions' metric reaches a field that asks spine1
// to turn by 0.4 rad, and, where RMF-Grad's own step swings the whole upper body, it turns
// spine1's child back (and the root along) so that the joints stay close to where they were.
TEST(MetricProjection, ReachesTheSetMovingTheJointsLeast) {
  const Skeleton& body = canonical_body();
  const int T = 6, JB = body.size(), m = 2;  // modelled joint 2 is spine1 (skeleton joint 3)
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 0.3);
  std::vector<Quatd> q(size_t(T) * JB);
  for (auto& r : q) r = so3::canonical_hemisphere(so3::exp_quat(Vector3d(g(rng), g(rng), g(rng))));
  std::vector<Vector3d> root(size_t(T), Vector3d(0, 1, 0));
  const Quatd p = so3::canonical_hemisphere(so3::plus(q[m + 1], Vector3d(0.4, 0, 0)));
  for (int t = 1; t < T; ++t) q[size_t(t) * JB + m + 1] = q[m + 1];  // every frame the same distance
  std::vector<Quatd> target(J, Quatd::identity());
  target[m] = p;
  PoseDistance field(target, m);
  auto moved = [&](const std::vector<Quatd>& a, const std::vector<Vector3d>& ra) {
    std::vector<Vector3d> p0(q.size()), p1(q.size());
    forward_kinematics(body, T, root.data(), q.data(), p0.data());
    forward_kinematics(body, T, ra.data(), a.data(), p1.data());
    double worst = 0;
    for (size_t i = 0; i < p0.size(); ++i) worst = std::max(worst, (p1[i] - p0[i]).norm());
    return worst;
  };
  MetricProjectionOptions o;
  o.max_iterations = 20;
  o.temporal_sigma = 0;  // frames on their own (the next test couples them)
  std::vector<Quatd> qm = q;
  std::vector<Vector3d> rm = root;
  const auto res = project_poses_in_position_metric(field, body, qm.data(), rm.data(), T, o);
  std::vector<Quatd> theta(size_t(T) * J), qg = q;
  for (int t = 0; t < T; ++t) std::copy_n(&q[size_t(t) * JB + 1], J, &theta[size_t(t) * J]);
  ProjectionOptions po;
  po.max_iterations = 20;
  project_poses(field, theta.data(), T, po);
  for (int t = 0; t < T; ++t) std::copy_n(&theta[size_t(t) * J], J, &qg[size_t(t) * JB + 1]);
  for (const auto& r : res) {
    EXPECT_TRUE(r.converged) << r.f_initial << " -> " << r.f_final;
    EXPECT_NEAR(r.f_initial, 0.2, 1e-3);  // arccos of the half angle
  }
  const double by_metric = moved(qm, rm), by_field = moved(qg, root);
  EXPECT_GT(by_field, 0.1);  // RMF-Grad turns spine1 and all above it
  EXPECT_LT(by_metric, 0.25 * by_field);
  // Large rotation costs bring the step back to the field's own direction.
  o.rotation_cost = 1e3;
  qm = q, rm = root;
  project_poses_in_position_metric(field, body, qm.data(), rm.data(), T, o);
  EXPECT_GT(moved(qm, rm), 0.5 * by_field);
  // Turns that cost almost nothing make the linear model take a twist about spine1's bone far
  // beyond where it holds; the dearer retries still reach the set.
  o.rotation_cost = 1e-6;
  o.max_cost_growth = 1e4;
  qm = q, rm = root;
  for (const auto& r : project_poses_in_position_metric(field, body, qm.data(), rm.data(), T, o))
    EXPECT_TRUE(r.converged) << r.f_final << " after " << r.iterations;
  EXPECT_LT(moved(qm, rm), 0.25 * by_field);
}

// Frames projected one by one move their joints by unrelated amounts, which shows as jitter; with
// temporal_sigma each step also follows the clip's smoothed moves, so the moves' second
// differences over time shrink while every frame still reaches the set.
TEST(MetricProjection, TemporalCouplingKeepsTheMovesSmoothOverTime) {
  const Skeleton& body = canonical_body();
  const int T = 40, JB = body.size(), m = 2;
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0, 0.3), wobble(0, 0.05);
  std::vector<Quatd> q(size_t(T) * JB);
  for (auto& r : q) r = so3::canonical_hemisphere(so3::exp_quat(Vector3d(g(rng), g(rng), g(rng))));
  // A smooth motion: frame t is frame 0 turned a little more each frame; the field asks for
  // spine1 at a pose each frame reaches by a different turn.
  for (int t = 1; t < T; ++t)
    for (int j = 0; j < JB; ++j) q[size_t(t) * JB + j] = so3::plus(q[size_t(j)], Vector3d(0.01 * t, 0, 0));
  for (int t = 0; t < T; ++t)
    q[size_t(t) * JB + m + 1] = so3::plus(q[size_t(t) * JB + m + 1], Vector3d(wobble(rng), wobble(rng), wobble(rng)));
  std::vector<Quatd> target(J, Quatd::identity());
  target[m] = q[m + 1];
  PoseDistance field(target, m);
  const std::vector<Vector3d> root(size_t(T), Vector3d(0, 1, 0));
  std::vector<Vector3d> p0(q.size());
  forward_kinematics(body, T, root.data(), q.data(), p0.data());
  auto jitter = [&](double sigma) {
    MetricProjectionOptions o;
    o.max_iterations = 20;
    o.temporal_sigma = sigma;
    std::vector<Quatd> a = q;
    std::vector<Vector3d> ra = root, p1(q.size());
    for (const auto& r : project_poses_in_position_metric(field, body, a.data(), ra.data(), T, o))
      EXPECT_LE(r.f_final, std::max(o.tolerance, 0.2 * r.f_initial)) << r.f_initial;
    forward_kinematics(body, T, ra.data(), a.data(), p1.data());
    double second = 0;
    for (int t = 1; t + 1 < T; ++t)
      for (int j = 0; j < JB; ++j) {
        auto d = [&](int u) { return Vector3d(p1[size_t(u) * JB + j] - p0[size_t(u) * JB + j]); };
        second += (d(t + 1) - 2 * d(t) + d(t - 1)).norm();
      }
    return second;
  };
  const double alone = jitter(0), coupled = jitter(1);
  EXPECT_GT(alone, 0);
  EXPECT_LT(coupled, 0.7 * alone);
}

namespace {

// A rotation prior with every mean at the identity and every covariance sigma^2 I.
RotationPrior loose_prior(double sigma) {
  RotationPrior p;
  for (int j = 0; j < kCanonicalJoints; ++j) p.covariance[size_t(j)] = sigma * sigma * Eigen::Matrix3d::Identity();
  EXPECT_TRUE(p.update_whitening());
  return p;
}

double max_joint_move(const Skeleton& s, const std::vector<Quatd>& a, const std::vector<Quatd>& b, int T) {
  std::vector<Vector3d> root(size_t(T), Vector3d(0, 1, 0)), pa(a.size()), pb(b.size());
  forward_kinematics(s, T, root.data(), a.data(), pa.data());
  forward_kinematics(s, T, root.data(), b.data(), pb.data());
  double m = 0;
  for (size_t i = 0; i < pa.size(); ++i) m = std::max(m, (pa[i] - pb[i]).norm());
  return m;
}

}  // namespace

// A knee the prior holds to a hinge about x sets the twist of the thigh above it: the thigh
// twisted by 0.7 rad (the knee turned back, no joint moved) returns to the twist that makes the
// knee a pure hinge again, although the thigh's own mean pulls 0.3 rad the other way; a leaf
// the positions cannot see goes to its mean. No joint moves.
TEST(FibreProjection, RotationPriorSetsTheTwistAboveAHinge) {
  const Skeleton& body = canonical_body();
  const int J = body.size(), hip = body.index_of("left_hip"), knee = body.index_of("left_knee"), wrist = body.index_of("left_wrist");
  RotationPrior p = loose_prior(1.0);
  const Vector3d u = body.offsets[size_t(knee)].normalized();
  p.mean[size_t(hip)] = so3::exp_quat(Vector3d(0.3 * u));
  p.covariance[size_t(hip)] = 0.09 * Eigen::Matrix3d::Identity();
  p.covariance[size_t(knee)] = Eigen::Vector3d(1.0, 3e-4, 3e-4).asDiagonal();
  p.mean[size_t(wrist)] = so3::exp_quat(Vector3d(0.2, 0.1, -0.3));
  p.covariance[size_t(wrist)] = 0.01 * Eigen::Matrix3d::Identity();
  ASSERT_TRUE(p.update_whitening());
  const int T = 3;
  std::vector<Quatd> q(size_t(T) * J, Quatd::identity());
  for (int t = 0; t < T; ++t) {
    Quatd* f = &q[size_t(t) * J];
    f[knee] = so3::exp_quat(Vector3d(0.6 + 0.3 * t, 0, 0));
    f[hip] = so3::exp_quat(Vector3d(0.7 * u));
    f[knee] = so3::exp_quat(Vector3d(-0.7 * u)) * f[knee];
  }
  const auto q0 = q;
  fit_fibre_to_prior(body, q.data(), T, p, FibrePriorFitOptions{20, 0.0});
  EXPECT_LT(max_joint_move(body, q0, q, T), 1e-9);
  for (int t = 0; t < T; ++t) {
    const Quatd* f = &q[size_t(t) * J];
    EXPECT_NEAR(so3::twist_angle(f[hip], u), 0.0, 0.02) << "frame " << t;
    EXPECT_LT(so3::geodesic_distance(f[knee], so3::exp_quat(Vector3d(0.6 + 0.3 * t, 0, 0))), 0.01);
    EXPECT_LT(so3::geodesic_distance(f[wrist], p.mean[size_t(wrist)]), 1e-6);
  }
}

// Children that sit on the joint (CMU's collars on spine3) do not pin its rotation: with them
// at zero length spine3's global rotation twists about the neck to its prior's mean, no joint
// moving; with the canonical collars it cannot turn at all (only its local rotation can, through
// the twists below it). spine1 and spine2 are held at the identity so that spine3's own twist
// has to do it.
TEST(FibreProjection, ChildrenAtTheJointLeaveItsTwistFree) {
  Skeleton cmu_like = canonical_body();
  const int J = cmu_like.size(), spine1 = cmu_like.index_of("spine1"), spine2 = cmu_like.index_of("spine2"),
            spine3 = cmu_like.index_of("spine3"), neck = cmu_like.index_of("neck");
  for (const char* c : {"left_collar", "right_collar"}) cmu_like.offsets[size_t(cmu_like.index_of(c))].setZero();
  RotationPrior p = loose_prior(1.0);
  const Vector3d u = cmu_like.offsets[size_t(neck)].normalized();
  p.mean[size_t(spine3)] = so3::exp_quat(Vector3d(0.4 * u));
  for (int j : {spine1, spine2, spine3}) p.covariance[size_t(j)] = 1e-4 * Eigen::Matrix3d::Identity();
  ASSERT_TRUE(p.update_whitening());
  auto global_spine3 = [&](const Skeleton& s, const std::vector<Quatd>& q) {
    const Vector3d root(0, 1, 0);
    std::vector<Vector3d> P(static_cast<size_t>(J));
    std::vector<Quatd> G(static_cast<size_t>(J));
    forward_kinematics(s, 1, &root, q.data(), P.data(), G.data());
    return G[size_t(spine3)];
  };
  const std::vector<Quatd> rest(size_t(J), Quatd::identity());
  std::vector<Quatd> q = rest;
  fit_fibre_to_prior(cmu_like, q.data(), 1, p, FibrePriorFitOptions{20, 0.0});
  EXPECT_LT(max_joint_move(cmu_like, rest, q, 1), 1e-9);
  EXPECT_NEAR(so3::twist_angle(global_spine3(cmu_like, q), u), 0.4, 0.01);
  std::vector<Quatd> c = rest;
  fit_fibre_to_prior(canonical_body(), c.data(), 1, p, FibrePriorFitOptions{20, 0.0});
  EXPECT_LT(max_joint_move(canonical_body(), rest, c, 1), 1e-9);
  EXPECT_LT(so3::geodesic_distance(global_spine3(canonical_body(), c), Quatd::identity()), 1e-9);
}

// The prior fit's Jacobian in the fibre's coordinates, against central differences of the
// residual along move_in_fibre, at random poses and a random prior (so every joint's term, every
// child's counter-turn and both frames of each smoothness term matter), on a CMU-like skeleton
// (free spine3) and the canonical one.
TEST(FibreProjection, PriorJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  auto random_rotation = [&](double s) { return so3::exp_quat(Vector3d(s * n01(rng), s * n01(rng), s * n01(rng))); };
  Skeleton cmu_like = canonical_body();
  for (const char* c : {"left_collar", "right_collar"}) cmu_like.offsets[size_t(cmu_like.index_of(c))].setZero();
  for (const bool joint : {false, true})
    for (const Skeleton& s : {canonical_body(), cmu_like}) {
      RotationPrior p;
      for (int j = 0; j < kCanonicalJoints; ++j) {
        p.mean[size_t(j)] = random_rotation(0.5);
        Eigen::Matrix3d L = Eigen::Matrix3d::Random();
        p.covariance[size_t(j)] = 0.05 * (L * L.transpose() + 0.1 * Eigen::Matrix3d::Identity());
      }
      if (joint) {
        const Eigen::MatrixXd L = Eigen::MatrixXd::Random(3 * kModelledJoints, 3 * kModelledJoints);
        p.joint_covariance = 0.01 * (L * L.transpose()) + 0.05 * Eigen::MatrixXd::Identity(L.rows(), L.cols());
      }
      ASSERT_TRUE(p.update_whitening());
      const int J = s.size(), T = 3;
      std::vector<Quatd> q(size_t(T) * J);
      for (auto& x : q) x = random_rotation(0.8);
      const Fibre fb = fibre_of(s);
      const long n = long(fb.slots.size());
      const FibrePriorModel m = fibre_prior_model(s, q.data(), T, p, 0.1);
      ASSERT_GT(n, 0);
      ASSERT_EQ(m.J_r_z.cols(), n * T);
      ASSERT_EQ(m.r.size(), 3 * kModelledJoints * (2 * T - 1));
      ASSERT_EQ(m.J_r_z.rows(), m.r.size());
      constexpr double h = 1e-6;
      for (long i = 0; i < m.J_r_z.cols(); ++i) {
        Eigen::VectorXd dz = Eigen::VectorXd::Zero(n);
        dz[i % n] = h;
        std::vector<Quatd> a = q, b = q;
        move_in_fibre(fb, dz, &a[size_t(i / n) * J]);
        move_in_fibre(fb, Eigen::VectorXd(-dz), &b[size_t(i / n) * J]);
        const Eigen::VectorXd fd = (fibre_prior_model(s, a.data(), T, p, 0.1).r - fibre_prior_model(s, b.data(), T, p, 0.1).r) / (2 * h);
        EXPECT_LT((fd - m.J_r_z.col(i)).norm(), 1e-6 * (1 + fd.norm())) << "coordinate " << i << (joint ? ", joint covariance" : "");
      }
      EXPECT_THROW(move_in_fibre(fb, Eigen::VectorXd::Zero(n + 1), q.data()), Error);
      // The fit's own normal equations (sparse, per joint) lead to a stationary point of this model,
      // from poses near the prior's mean (where Gauss-Newton converges fast).
      for (int t = 0; t < T; ++t)
        for (int j = 0; j < J; ++j) q[size_t(t) * J + j] = p.mean[size_t(j)] * random_rotation(0.2);
      const std::vector<Quatd> q0 = q;
      std::vector<Quatd> one_step = q;
      const auto short_fit = fit_fibre_to_prior(s, one_step.data(), T, p, FibrePriorFitOptions{1, 0.1});
      EXPECT_FALSE(short_fit.converged) << "one step from a random start has not converged";
      EXPECT_LE(short_fit.accepted_steps, 1);
      const auto res = fit_fibre_to_prior(s, q.data(), T, p, FibrePriorFitOptions{100, 0.1});
      EXPECT_LT(res.final_cost, res.initial_cost);
      EXPECT_TRUE(res.converged);
      const FibrePriorModel end = fibre_prior_model(s, q.data(), T, p, 0.1);
      EXPECT_NEAR(end.r.squaredNorm(), res.final_cost, 1e-9 * res.final_cost);
      const FibrePriorModel start = fibre_prior_model(s, q0.data(), T, p, 0.1);
      const double g0 = (start.J_r_z.transpose() * start.r).norm(), g1 = (end.J_r_z.transpose() * end.r).norm();
      EXPECT_LT(g1, 1e-4 * end.J_r_z.norm() * end.r.norm()) << (joint ? "joint covariance" : "independent");
      EXPECT_LT(g1, 1e-3 * g0);
    }
}

// Where the arm is straight the elbow's hinge no longer says how the upper arm is twisted: fitted
// alone, that frame's shoulder twist falls to its prior's mean, while with the smoothness term the
// bent frames beside it carry theirs (the truth's 0.7 rad) across. The fit ends at a stationary
// point of its model (J^T r = 0) and moves no joint.
TEST(FibreProjection, SmoothedPriorFitCarriesTwistsAcrossFrames) {
  const Skeleton body = canonical_body();
  const int J = body.size(), T = 5, shoulder = body.index_of("left_shoulder"), elbow = body.index_of("left_elbow");
  const Vector3d u = body.offsets[size_t(elbow)].normalized();
  const Vector3d h = u.cross(Vector3d(0, 0, 1)).normalized();  // the elbow's hinge, normal to the arm
  ASSERT_NEAR(u.dot(body.offsets[size_t(body.index_of("left_wrist"))].normalized()), 1.0, 1e-9);
  RotationPrior p = loose_prior(0.3);
  p.covariance[size_t(shoulder)] = 4 * Eigen::Matrix3d::Identity();
  p.covariance[size_t(elbow)] = h * h.transpose() + 1e-5 * (Eigen::Matrix3d::Identity() - h * h.transpose());
  ASSERT_TRUE(p.update_whitening());
  // The truth twists the shoulder by 0.7 and bends the elbow (frame 2: straight); the start moves
  // the twist into the elbow, which the positions cannot tell apart.
  std::vector<Quatd> q(size_t(T) * J, Quatd::identity());
  for (int t = 0; t < T; ++t)
    q[size_t(t) * J + elbow] = so3::exp_quat(Vector3d(0.7 * u)) * so3::exp_quat(Vector3d((t == 2 ? 0.0 : 0.8) * h));
  auto shoulder_twist = [&](const std::vector<Quatd>& x, int t) { return so3::twist_angle(x[size_t(t) * J + shoulder], u); };
  std::vector<Quatd> alone = q, smooth = q;
  const auto r0 = fit_fibre_to_prior(body, alone.data(), T, p, FibrePriorFitOptions{30, 0.0});
  const auto r1 = fit_fibre_to_prior(body, smooth.data(), T, p, FibrePriorFitOptions{30, 0.05});
  EXPECT_LT(r0.final_cost, r0.initial_cost);
  EXPECT_LT(r1.final_cost, r1.initial_cost);
  for (int t : {0, 1, 3, 4}) {
    EXPECT_NEAR(shoulder_twist(alone, t), 0.7, 0.03) << "frame " << t;
    EXPECT_NEAR(shoulder_twist(smooth, t), 0.7, 0.05) << "frame " << t;
  }
  EXPECT_NEAR(shoulder_twist(alone, 2), 0.0, 0.03);
  EXPECT_NEAR(shoulder_twist(smooth, 2), 0.7, 0.1);
  EXPECT_LT(max_joint_move(body, q, smooth, T), 1e-9);
  const FibrePriorModel m = fibre_prior_model(body, smooth.data(), T, p, 0.05);
  EXPECT_LT((m.J_r_z.transpose() * m.r).norm(), 1e-6 * (1 + m.r.norm()));
}

// With a joint covariance the rotations positions fix inform those they do not: spine1's swing
// (outside the fibre) is correlated 0.9 with the left shoulder's twist, so the fit sets that twist
// to its conditional mean 0.9 x 0.3 rad; with independent joints it stays at its own mean, 0.
TEST(FibreProjection, JointRotationPriorSetsAnUnseenTwistFromASeenRotation) {
  const Skeleton body = canonical_body();
  const int J = body.size(), spine1 = body.index_of("spine1"), shoulder = body.index_of("left_shoulder");
  const Vector3d u = body.offsets[size_t(body.index_of("left_elbow"))].normalized();
  const Vector3d x = body.offsets[size_t(body.index_of("spine2"))].normalized().unitOrthogonal();
  RotationPrior p = loose_prior(0.1);
  const long n = 3 * kModelledJoints;
  Eigen::VectorXd a = Eigen::VectorXd::Zero(n), b = Eigen::VectorXd::Zero(n);
  a.segment<3>(3 * (spine1 - 1)) = x;
  b.segment<3>(3 * (shoulder - 1)) = u;
  p.joint_covariance = 0.01 * Eigen::MatrixXd::Identity(n, n) + 0.009 * (a * b.transpose() + b * a.transpose());
  ASSERT_TRUE(p.update_whitening());
  std::vector<Quatd> q(static_cast<size_t>(J), Quatd::identity());
  q[size_t(spine1)] = so3::exp_quat(Vector3d(0.3 * x));
  std::vector<Quatd> independent = q;
  fit_fibre_to_prior(body, q.data(), 1, p, FibrePriorFitOptions{30, 0.0});
  EXPECT_NEAR(so3::twist_angle(q[size_t(shoulder)], u), 0.27, 0.01);
  EXPECT_LT(so3::geodesic_distance(q[size_t(spine1)], so3::exp_quat(Vector3d(0.3 * x))), 1e-6) << "spine1's swing is not in the fibre";
  RotationPrior separate = p;
  separate.joint_covariance.resize(0, 0);
  ASSERT_TRUE(separate.update_whitening());
  fit_fibre_to_prior(body, independent.data(), 1, separate, FibrePriorFitOptions{30, 0.0});
  EXPECT_NEAR(so3::twist_angle(independent[size_t(shoulder)], u), 0.0, 0.01);
}

// Draws of the prior have its mean and covariance: the sample covariance of Log(mean_j^-1 q_j)
// over many draws matches C, a joint covariance with correlations between joints included (a
// draw that used the whitening W instead of W^-1, or its transpose, would not).
TEST(RotationPrior, DrawsHaveThePriorsCovariance) {
  const long n = 3 * kModelledJoints;
  std::mt19937 rng(21);
  std::normal_distribution<double> g(0, 1);
  RotationPrior p = loose_prior(0.1);
  for (int j = 1; j < kCanonicalJoints; ++j) p.mean[size_t(j)] = so3::exp_quat(Vector3d(0.5 * Vector3d(g(rng), g(rng), g(rng))));
  Eigen::MatrixXd a(n, n);
  for (long k = 0; k < a.size(); ++k) a(k) = 0.03 * g(rng);
  p.joint_covariance = a * a.transpose() + 0.004 * Eigen::MatrixXd::Identity(n, n);
  ASSERT_TRUE(p.update_whitening());
  for (const bool joint : {true, false}) {
    RotationPrior q = p;
    if (!joint) {
      q.joint_covariance.resize(0, 0);
      ASSERT_TRUE(q.update_whitening());
    }
    const int draws = 20000;
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(n, n);
    std::vector<Quatd> r(size_t(kCanonicalJoints), Quatd::identity());
    for (int d = 0; d < draws; ++d) {
      Eigen::VectorXd z(n), e(n);
      for (long k = 0; k < n; ++k) z[k] = g(rng);
      sample_rotation_prior(q, z, r.data());
      for (int m = 0; m < kModelledJoints; ++m) e.segment<3>(3 * m) = so3::minus(r[size_t(m + 1)], q.mean[size_t(m + 1)]);
      S += e * e.transpose() / draws;
    }
    Eigen::MatrixXd C(n, n);
    if (joint)
      C = q.joint_covariance;
    else {
      C.setZero();
      for (int m = 0; m < kModelledJoints; ++m) C.block<3, 3>(3 * m, 3 * m) = q.covariance[size_t(m + 1)];
    }
    EXPECT_LT((S - C).cwiseAbs().maxCoeff(), 0.05 * C.diagonal().maxCoeff()) << (joint ? "joint" : "independent");
  }
}

namespace {

// A window prior of `length` frames with a random orthonormal basis of the given rank.
WindowPrior random_window_prior(int length, int rank, std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  WindowPrior p;
  p.length = length;
  const int D = p.dimension();
  Eigen::MatrixXd a(D, rank);
  for (long k = 0; k < a.size(); ++k) a(k) = g(rng);
  p.basis = Eigen::HouseholderQR<Eigen::MatrixXd>(a).householderQ() * Eigen::MatrixXd::Identity(D, rank);
  p.variance.resize(rank);
  for (int k = 0; k < rank; ++k) p.variance[k] = 0.5 / (1 + k);
  p.residual_variance = 1e-3;
  p.mean.resize(D);
  for (int k = 0; k < D; ++k) p.mean[k] = 0.1 * g(rng);
  return p;
}

std::vector<Vector3d> random_points(int count, std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  std::vector<Vector3d> p(static_cast<size_t>(count));
  for (auto& x : p) x = 0.3 * Vector3d(g(rng), g(rng), g(rng));
  return p;
}

}  // namespace

TEST(WindowPrior, CostIsTheDenseGaussiansAndItsGradientMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  const WindowPrior p = random_window_prior(3, 10, rng);
  const int T = 8, J = p.joints, D = p.dimension();
  std::vector<Vector3d> x = random_points(T * J, rng);
  const auto windows = window_frames(p, x.data(), T, 2);
  ASSERT_EQ(windows.size(), 4u);  // starts 0, 2, 4 and the last full window at 5
  EXPECT_EQ(windows.back().start, 5);
  const Eigen::MatrixXd U = p.basis;
  const Eigen::MatrixXd C =
      U * p.variance.asDiagonal() * U.transpose() + p.residual_variance * (Eigen::MatrixXd::Identity(D, D) - U * U.transpose());
  const Eigen::MatrixXd P = C.inverse();
  double dense = 0;
  for (const WindowFrame& f : windows) {
    const Eigen::VectorXd r = window_coordinates(p, f, x.data()) - p.mean;
    dense += 0.5 * r.dot(P * r);
  }
  std::vector<Vector3d> grad(x.size(), Vector3d::Zero());
  const double cost = window_prior_cost(p, windows, x.data(), grad.data());
  EXPECT_NEAR(cost, dense, 1e-8 * dense);
  const double h = 1e-6;
  for (int k : {0, 23, 5 * J + 7, 7 * J + 21})
    for (int a = 0; a < 3; ++a) {
      std::vector<Vector3d> up = x, down = x;
      up[size_t(k)][a] += h, down[size_t(k)][a] -= h;
      const double fd = (window_prior_cost(p, windows, up.data(), nullptr) - window_prior_cost(p, windows, down.data(), nullptr)) / (2 * h);
      EXPECT_NEAR(grad[size_t(k)][a], fd, 1e-5 * (1 + std::abs(fd))) << "point " << k << " axis " << a;
    }
}

// The float evaluator the tasks call against the double reference: the weighted cost, and the
// weighted gradient added to what the buffer already holds, over calls that reuse its buffers.
TEST(WindowPrior, EvaluatorMatchesTheReference) {
  std::mt19937 rng(7);
  const WindowPrior p = random_window_prior(6, 12, rng);
  WindowPriorEvaluator ev(p);
  for (int T : {20, 9}) {
    const std::vector<Vector3d> x = random_points(T * p.joints, rng);
    const auto windows = window_frames(p, x.data(), T, 3);
    std::vector<Vector3d> ref(x.size(), Vector3d::Zero()), got(x.size(), Vector3d::Ones());
    const double w = 0.7, cost = window_prior_cost(p, windows, x.data(), ref.data());
    EXPECT_NEAR(ev.cost(windows, x.data(), w, got.data()), w * cost, 1e-5 * w * cost) << T;
    EXPECT_NEAR(ev.cost(windows, x.data(), w, nullptr), w * cost, 1e-5 * w * cost) << T;
    double scale = 0, worst = 0;
    for (size_t k = 0; k < x.size(); ++k) {
      scale = std::max(scale, (w * ref[k]).cwiseAbs().maxCoeff());
      worst = std::max(worst, (got[k] - Vector3d::Ones() - w * ref[k]).cwiseAbs().maxCoeff());
    }
    EXPECT_GT(scale, 0) << T;
    EXPECT_LT(worst, 1e-4 * scale) << T;
  }
  EXPECT_EQ(WindowPriorEvaluator(WindowPrior{}).cost({}, nullptr, 1.0, nullptr), 0.0);
}

TEST(WindowPrior, CoordinatesIgnoreWhereTheBodyStandsAndFaces) {
  std::mt19937 rng(6);
  const WindowPrior p = random_window_prior(4, 3, rng);
  const int T = 4, J = p.joints;
  const std::vector<Vector3d> x = random_points(T * J, rng);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(2.1, Vector3d::UnitY()).toRotationMatrix();
  std::vector<Vector3d> moved(x.size());
  for (size_t k = 0; k < x.size(); ++k) moved[k] = R * x[k] + Vector3d(3, 0.5, -2);
  const Eigen::VectorXd a = window_coordinates(p, window_frames(p, x.data(), T, 1)[0], x.data());
  const Eigen::VectorXd b = window_coordinates(p, window_frames(p, moved.data(), T, 1)[0], moved.data());
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-12);
  // The mean hip vector faces +x in the window's frame.
  Vector3d hips = Vector3d::Zero();
  for (int l = 0; l < T; ++l) hips += a.segment<3>(3 * (l * J + 1)) - a.segment<3>(3 * (l * J + 2));
  EXPECT_GT(hips.x(), 0);
  EXPECT_NEAR(hips.z(), 0, 1e-12);
  // A turn about another axis is not ignored.
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.5, Vector3d::UnitX()).toRotationMatrix();
  for (size_t k = 0; k < x.size(); ++k) moved[k] = tilt * x[k];
  const Eigen::VectorXd c = window_coordinates(p, window_frames(p, moved.data(), T, 1)[0], moved.data());
  EXPECT_GT((a - c).cwiseAbs().maxCoeff(), 1e-2);
}

// The Wiener filter: with no noise it returns the joints; on windows drawn from the prior's own
// Gaussian with noise added it brings them closer to the truth than the noisy joints are.
TEST(WindowPrior, FilterIsExactWithoutNoiseAndRemovesNoiseTheGaussianExplains) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 1);
  WindowPrior p = random_window_prior(4, 8, rng);
  p.residual_variance = 1e-6;
  const int T = 4, J = p.joints;
  const std::vector<Vector3d> x = random_points(T * J, rng);
  const auto same = window_prior_filter(p, x, x, T, 0.0);
  for (size_t k = 0; k < x.size(); ++k) EXPECT_LT((same[k] - x[k]).norm(), 1e-10);
  // A window of the Gaussian, filtered in the identity frame: `framing` has its centre at 0 and
  // its hips along +x.
  std::vector<Vector3d> framing(x.size(), Vector3d::Zero());
  for (int t = 0; t < T; ++t) framing[size_t(t * J + 1)] = Vector3d(1, 0, 0), framing[size_t(t * J + 2)] = Vector3d(-1, 0, 0);
  Eigen::VectorXd c(8);
  for (int k = 0; k < 8; ++k) c[k] = std::sqrt(p.variance[k]) * g(rng);
  const Eigen::VectorXd z = p.mean + p.basis * c;
  std::vector<Vector3d> truth(x.size()), noisy(x.size());
  for (int k = 0; k < T * J; ++k) truth[size_t(k)] = z.segment<3>(3 * k);
  const double sigma = 0.05;
  for (size_t k = 0; k < x.size(); ++k) noisy[k] = truth[k] + sigma * Vector3d(g(rng), g(rng), g(rng));
  const auto filtered = window_prior_filter(p, noisy, framing, T, sigma * sigma);
  double before = 0, after = 0;
  for (size_t k = 0; k < x.size(); ++k) before += (noisy[k] - truth[k]).norm(), after += (filtered[k] - truth[k]).norm();
  EXPECT_LT(after, 0.5 * before);
}
