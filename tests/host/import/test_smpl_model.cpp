// SMPL-family skinning (host/import/smpl_model.cpp) against an independent LBS written here from
// smplx's equations (posedirs in its transposed (P, 3V) layout, 4x4 transforms, world rotations by
// quaternion products), joints against forward kinematics, and hostile model files refused.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstring>
#include <random>

#include "host/import/smpl_model.hpp"
#include "host/io/npy.hpp"
#include "host/io/npz.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/synthetic.hpp"
#include "kernels/error.hpp"
#include "kernels/so3/so3.hpp"
#include "smpl_fixture.hpp"
#include "test_support.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

std::string write_model(const npz::Members& m, const std::string& name) {
  const std::string path = (test::scratch(name) / "model.npz").string();
  io::write_file_atomic(path, npz::format(m, true));
  return path;
}

std::vector<double> array_of(const npz::Members& m, const std::string& key) { return npy::parse_numbers(m.at(key), key).data; }

// smplx's lbs() as its Python reads, from the raw arrays: nothing shared with skin_smpl.
std::vector<Vector3d> reference_lbs(const npz::Members& f, const std::vector<double>& betas, const std::vector<Quatd>& pose,
                                    const Vector3d& transl) {
  const std::vector<double> vt = array_of(f, "v_template"), sd = array_of(f, "shapedirs"), pd = array_of(f, "posedirs");
  const std::vector<double> jr = array_of(f, "J_regressor"), w = array_of(f, "weights"), kt = array_of(f, "kintree_table");
  const long V = long(vt.size() / 3), NJ = long(w.size()) / V, S = long(sd.size()) / (3 * V), P = 9 * (NJ - 1);
  Eigen::MatrixXd v_shaped(V, 3);
  for (long v = 0; v < V; ++v)
    for (int c = 0; c < 3; ++c) {
      v_shaped(v, c) = vt[size_t(3 * v + c)];
      for (long k = 0; k < std::min<long>(S, long(betas.size())); ++k) v_shaped(v, c) += sd[size_t((3 * v + c) * S + k)] * betas[size_t(k)];
    }
  Eigen::MatrixXd J = Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(jr.data(), NJ, V) * v_shaped;
  // posedirs reshaped to (3V, P) and transposed, as smplx keeps it.
  Eigen::MatrixXd posedirs_T = Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(pd.data(), 3 * V, P).transpose();
  Eigen::RowVectorXd feature(P);
  std::vector<Eigen::Matrix3d> R(size_t(NJ), Eigen::Matrix3d::Identity());
  for (size_t j = 0; j < pose.size(); ++j) R[j] = so3::matrix_from_quat(pose[j]);
  for (long j = 1; j < NJ; ++j) {
    const Eigen::Matrix3d d = R[size_t(j)] - Eigen::Matrix3d::Identity();
    for (int k = 0; k < 9; ++k) feature[(j - 1) * 9 + k] = d(k / 3, k % 3);
  }
  const Eigen::RowVectorXd offsets = feature * posedirs_T;
  std::vector<Eigen::Matrix4d> G(static_cast<size_t>(NJ));
  for (long j = 0; j < NJ; ++j) {
    Eigen::Matrix4d local = Eigen::Matrix4d::Identity();
    local.topLeftCorner<3, 3>() = R[size_t(j)];
    const long p = j == 0 ? -1 : long(kt[size_t(j)]);
    local.topRightCorner<3, 1>() = (J.row(j) - (p < 0 ? Eigen::RowVector3d::Zero() : Eigen::RowVector3d(J.row(p)))).transpose();
    G[size_t(j)] = p < 0 ? local : Eigen::Matrix4d(G[size_t(p)] * local);
  }
  std::vector<Vector3d> out(static_cast<size_t>(V));
  for (long v = 0; v < V; ++v) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Zero();
    for (long j = 0; j < NJ; ++j) {
      Eigen::Matrix4d A = G[size_t(j)];
      A.topRightCorner<3, 1>() -= G[size_t(j)].topLeftCorner<3, 3>() * J.row(j).transpose();
      T += w[size_t(v * NJ + j)] * A;
    }
    Eigen::Vector4d x(v_shaped(v, 0) + offsets[3 * v], v_shaped(v, 1) + offsets[3 * v + 1], v_shaped(v, 2) + offsets[3 * v + 2], 1);
    out[size_t(v)] = (T * x).head<3>() + transl;
  }
  return out;
}

std::vector<Quatd> random_pose(int n, std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> g(0, scale);
  std::vector<Quatd> q;
  for (int j = 0; j < n; ++j) q.push_back(so3::exp_quat(Vector3d(g(rng), g(rng), g(rng))));
  return q;
}

void expect_refused(const npz::Members& f, const std::string& fragment) {
  const std::string path = write_model(f, "bad_smpl.npz");
  try {
    read_smpl_model(path);
    ADD_FAILURE() << "accepted; expected: " << fragment;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
}

}  // namespace

TEST(SmplModel, SkinningEqualsAnIndependentLbsForSmplAndSmplxShapes) {
  for (int joints : {24, 55}) {
    const npz::Members f = test::synthetic_smpl_members(joints, 8, joints == 55 ? 20 : 10, uint64_t(joints));
    const SmplModel model = read_smpl_model(write_model(f, "smpl.npz"));
    EXPECT_EQ(model.kind, joints == 24 ? "SMPL" : "SMPL-X");
    EXPECT_EQ(model.pose_basis, 9 * (joints - 1));
    std::mt19937_64 rng(3);
    for (int trial = 0; trial < 3; ++trial) {
      std::vector<double> betas(size_t(trial == 0 ? 0 : 16));
      std::normal_distribution<double> g(0, 1);
      for (double& b : betas) b = g(rng);
      // A 22-joint pose (hands identity) and a full one.
      const int n = trial == 2 ? joints : kCanonicalJoints;
      const std::vector<Quatd> pose = random_pose(n, rng, 0.6);
      const SmplShape shape = shape_smpl(model, betas);
      const Vector3d pelvis(0.3, 1.1, -0.2);
      std::vector<Vector3d> posed;
      const std::vector<Vector3d> got = skin_smpl(model, shape, pose.data(), n, pelvis, &posed);
      const std::vector<Vector3d> want = reference_lbs(f, betas, pose, pelvis - shape.joints[0]);
      ASSERT_EQ(got.size(), want.size());
      double worst = 0;
      for (size_t v = 0; v < got.size(); ++v) worst = std::max(worst, (got[v] - want[v]).norm());
      EXPECT_LT(worst, 1e-6) << joints << " joints, trial " << trial;
      EXPECT_LT((posed[0] - pelvis).norm(), 1e-12);
    }
  }
}

TEST(SmplModel, PosedJointsEqualForwardKinematicsOnTheShapedSkeleton) {
  const npz::Members f = test::synthetic_smpl_members();
  const SmplModel model = read_smpl_model(write_model(f, "smpl_fk.npz"));
  const SmplShape shape = shape_smpl(model, {0.5, -1.0, 2.0});
  Motion m = synthetic_walk(12);
  m.skeleton = smpl_skeleton(shape);
  const std::vector<Vector3d> P = m.joint_positions();
  for (int t = 0; t < m.frames; ++t) {
    std::vector<Vector3d> posed;
    skin_smpl(model, shape, &m.local[size_t(t) * kCanonicalJoints], kCanonicalJoints, P[size_t(t) * kCanonicalJoints], &posed);
    for (int j = 0; j < kCanonicalJoints; ++j) EXPECT_LT((posed[size_t(j)] - P[size_t(t) * kCanonicalJoints + j]).norm(), 1e-5);
  }
  // The rest pose without betas is the template, moved to the pelvis.
  const SmplShape rest = shape_smpl(model, {});
  std::vector<Quatd> identity(kCanonicalJoints, Quatd::identity());
  const std::vector<Vector3d> v = skin_smpl(model, rest, identity.data(), kCanonicalJoints, rest.joints[0]);
  const std::vector<double> vt = array_of(f, "v_template");
  for (size_t k = 0; k < v.size(); ++k) EXPECT_LT((v[k] - Vector3d(vt[3 * k], vt[3 * k + 1], vt[3 * k + 2])).norm(), 1e-12);
  // A whole motion, frame by frame, and one frame as OBJ.
  const std::vector<Vector3d> all = motion_vertices(model, shape, m);
  ASSERT_EQ(all.size(), size_t(m.frames * model.vertices));
  const std::string obj = obj_bytes({all.begin(), all.begin() + model.vertices}, model.faces, "frame 0");
  EXPECT_EQ(std::count(obj.begin(), obj.end(), '\n'), 1 + model.vertices + long(model.faces.size() / 3));
  EXPECT_NE(obj.find("\nf 1 2 3\n"), std::string::npos);
}

TEST(SmplModel, IntegerArraysReadExactly) {
  const npz::Members f = test::synthetic_smpl_members();
  const npy::Array kt = npy::parse_numbers(f.at("kintree_table"), "kt");
  EXPECT_EQ(kt.data[0], 4294967295.0);
  EXPECT_EQ(kt.data[23], 21.0);
  // The float reader still refuses integers: a joint file of integers is a mistake, not data.
  EXPECT_THROW(npy::parse(f.at("kintree_table"), "kt"), Error);
  const SmplModel floats = read_smpl_model(write_model(test::synthetic_smpl_members(24, 12, 10, 7, false), "smpl_float_faces.npz"));
  EXPECT_EQ(floats.faces, read_smpl_model(write_model(f, "smpl_int_faces.npz")).faces);
}

TEST(SmplModel, HostileModelFilesAreRefusedWithOneLine) {
  const npz::Members good = test::synthetic_smpl_members();
  for (const char* key : {"v_template", "shapedirs", "posedirs", "J_regressor", "weights", "kintree_table"}) {
    npz::Members f = good;
    f.erase(key);
    expect_refused(f, std::string("no '") + key + "'");
  }
  npz::Members f = good;
  f["posedirs"] = npy::format(npy::Array{{10, 3, 207}, std::vector<double>(6210, 0.0)}, true);
  expect_refused(f, "posedirs");
  f = good;
  npy::Array kt = npy::parse_numbers(good.at("kintree_table"), "kt");
  kt.data[5] = 9;  // joint 5's parent after it
  f["kintree_table"] = npy::format(kt, true);
  expect_refused(f, "parents must come first");
  kt.data[5] = 1;  // in order, but not SMPL's tree
  f["kintree_table"] = npy::format(kt, true);
  expect_refused(f, "SMPL order");
  f = good;
  npy::Array faces = npy::parse_numbers(good.at("f"), "f");
  faces.data[4] = 1e6;
  f["f"] = npy::format(faces, true);
  expect_refused(f, "face names vertex");
  f = good;
  // A NaN weight (npy::format refuses to write one): the bytes of the fourth value replaced.
  std::string weights = good.at("weights");
  const size_t values = npy::parse_numbers(weights, "w").data.size();
  const double nan = std::nan("");
  std::memcpy(&weights[weights.size() - 8 * values + 3 * 8], &nan, 8);
  f["weights"] = weights;
  expect_refused(f, "NaN");
  const std::string truncated = (test::scratch("truncated_smpl") / "model.npz").string();
  const std::string bytes = npz::format(good, true);
  io::write_file_atomic(truncated, bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(read_smpl_model(truncated), Error);
  EXPECT_THROW(read_smpl_model((test::scratch("no_smpl") / "model.npz").string()), Error);
}
