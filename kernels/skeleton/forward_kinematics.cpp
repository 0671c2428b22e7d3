// Forward kinematics and its analytic Jacobian (DESIGN §2, §5): the oracle for every FK-based energy.
#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf {

using Eigen::Vector3d;

void forward_kinematics(const Skeleton& skel, int frames, const Vector3d* root, const Quatd* local, Vector3d* positions, Quatd* globals) {
  const int J = skel.size();
#pragma omp parallel for schedule(static) if (frames > 256)
  for (int t = 0; t < frames; ++t) {
    std::vector<Quatd> g_local(globals ? 0 : J);
    Quatd* G = globals ? globals + size_t(t) * J : g_local.data();
    const Quatd* R = local + size_t(t) * J;
    Vector3d* P = positions + size_t(t) * J;
    G[0] = R[0];
    P[0] = root[t] + skel.offsets[0];
    for (int j = 1; j < J; ++j) {
      const int p = skel.parents[j];
      G[j] = G[p] * R[j];
      P[j] = P[p] + so3::act(G[p], skel.offsets[j]);
    }
  }
}

Eigen::MatrixXd position_jacobian(const Skeleton& skel, const Vector3d& root, const Quatd* local) {
  const int J = skel.size();
  std::vector<Vector3d> P(J);
  std::vector<Quatd> G(J);
  forward_kinematics(skel, 1, &root, local, P.data(), G.data());
  const FkJacobianLayout L{J};
  Eigen::MatrixXd Jac = Eigen::MatrixXd::Zero(L.rows(), L.cols());
  std::vector<Eigen::Matrix3d> Gm(J);
  for (int j = 0; j < J; ++j) Gm[j] = so3::matrix_from_quat(G[j]);
  for (int i = 0; i < J; ++i) {
    Jac.block<3, 3>(3 * i, L.translation()).setIdentity();
    // Perturbing R_k by Exp(d) swings every strict descendant i about p_k: dp_i = -[p_i - p_k]x G_k d.
    for (int k = skel.parents[i]; k >= 0; k = skel.parents[k])
      Jac.block<3, 3>(3 * i, L.rotation(k)) = -so3::hat<double>(P[i] - P[k]) * Gm[k];
    // Lengthening bone m moves m and its whole subtree along G_parent(m) * direction_m.
    for (int m = i; m > 0; m = skel.parents[m]) {
      const double n = skel.offsets[m].norm();
      if (n > 0) Jac.block<3, 1>(3 * i, L.bone_length(m)) = Gm[skel.parents[m]] * (skel.offsets[m] / n);
    }
  }
  return Jac;
}

Eigen::MatrixXd position_normal_matrix(const Skeleton& skel, const Vector3d& root, const Quatd* local, const double* weights) {
  const int J = skel.size();
  std::vector<Vector3d> P(J);
  std::vector<Quatd> G(J);
  forward_kinematics(skel, 1, &root, local, P.data(), G.data());
  return position_normal_matrix(skel, P.data(), G.data(), weights);
}

Eigen::MatrixXd position_normal_matrix(const Skeleton& skel, const Vector3d* P, const Quatd* G, const double* weights) {
  const int J = skel.size(), t = 3 * J;
  std::vector<Eigen::Matrix3d> Gm(J);
  for (int j = 0; j < J; ++j) Gm[j] = so3::matrix_from_quat(G[j]);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(t + 3, t + 3);
  std::vector<int> above;
  std::vector<Eigen::Matrix3d> B;
  for (int i = 0; i < J; ++i) {
    const double w = weights ? weights[i] : 1.0;
    if (w == 0) continue;
    above.clear(), B.clear();
    for (int k = skel.parents[i]; k >= 0; k = skel.parents[k]) above.push_back(k), B.push_back(-so3::hat<double>(P[i] - P[k]) * Gm[k]);
    M.block<3, 3>(t, t).diagonal().array() += w;
    for (size_t a = 0; a < above.size(); ++a) {
      const int k = above[a];
      const Eigen::Matrix3d wB = w * B[a].transpose();
      M.block<3, 3>(3 * k, t) += wB;
      for (size_t b = 0; b <= a; ++b) M.block<3, 3>(3 * k, 3 * above[b]) += wB * B[b];
    }
  }
  // Parents precede children, so block (k, l) with k further up the chain sits above the
  // diagonal, as does the rotation-translation block; the diagonal blocks are whole. Mirror.
  for (int c = 0; c < t + 3; ++c)
    for (int r = c + 1; r < t + 3; ++r) M(r, c) = M(c, r);
  return M;
}

Eigen::VectorXd position_gradient_vector(const Skeleton& skel, const Vector3d* P, const Quatd* G, const Vector3d* r) {
  const int J = skel.size();
  const FkJacobianLayout L{J};
  std::vector<Vector3d> rot(J, Vector3d::Zero());
  std::vector<double> bone(J, 0.0);
  Vector3d root = Vector3d::Zero();
  add_position_gradient(skel, P, G, r, rot.data(), root, bone.data());
  Eigen::VectorXd out(3 * J + 3);
  for (int k = 0; k < J; ++k) out.segment<3>(L.rotation(k)) = rot[k];
  out.segment<3>(L.translation()) = root;
  return out;
}

void add_position_gradient(const Skeleton& skel, const Vector3d* P, const Quatd* G, const Vector3d* r, Vector3d* rot, Vector3d& root,
                           double* bone) {
  const int J = skel.size();
  // S_k = sum of r_i and M_k = sum of p_i x r_i over k's strict descendants (children first, as
  // parents precede children). Perturbing R_k by Exp(d) moves descendant i by -[p_i - p_k]x G_k d,
  // so dE/dd = G_k^T (M_k - p_k x S_k); lengthening bone m moves m's subtree along G_parent o_m/|o_m|.
  thread_local std::vector<Vector3d> S, M;  // called once per frame: no allocation after the first
  S.assign(size_t(J), Vector3d::Zero());
  M.assign(size_t(J), Vector3d::Zero());
  for (int j = J; j-- > 1;) {
    const int p = skel.parents[j];
    const Vector3d sub = r[j] + S[j];
    const double n = skel.offsets[j].norm();
    if (n > 0) bone[j] += sub.dot(so3::act(G[p], Vector3d(skel.offsets[j] / n)));
    S[p] += sub;
    M[p] += P[j].cross(r[j]) + M[j];
  }
  for (int k = 0; k < J; ++k) rot[k] += so3::act(G[k].conjugate(), Vector3d(M[k] - P[k].cross(S[k])));
  root += r[0] + S[0];
}

}  // namespace nrmf
