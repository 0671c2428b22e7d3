// The clip-wide prior fit of fibre_prior_fit.hpp: Levenberg-Marquardt with the closed-form
// Jacobian, its normal equations block-tridiagonal in time and solved by block elimination.
#include "kernels/projection/fibre_prior_fit.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <vector>

#include "kernels/projection/fibre.hpp"

namespace nrmf {

using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {

constexpr int JM = kModelledJoints;

// The turns of the fibre, per modelled joint: (coordinate, the joint's right turn per unit of
// it). Coordinate i of joint m turns m by v (its twist axis or a body axis), each child c by
// Exp(-v) on the left, which is q_c Exp(-R_c^T v). A joint moves with its own coordinates and its
// parent's, so each list is short, and the terms that are block-diagonal over joints
// (smoothness, independent priors) cost O(J) per frame.
using Turns = std::array<std::vector<std::pair<int, Vector3d>>, JM>;

Turns turns_by_joint(const Fibre& fb, const Quatd* q) {
  Turns t;
  for (size_t i = 0; i < fb.slots.size(); ++i) {
    const int m = fb.slots[i].first;
    const Vector3d v = fb.direction(i);
    t[size_t(m)].emplace_back(int(i), v);
    for (int c : fb.children[size_t(m)]) t[size_t(c - 1)].emplace_back(int(i), -so3::act(q[c].conjugate(), v));
  }
  return t;
}

// The same turns dense, J_delta_z (3 JM x slots), for the dense model.
MatrixXd turns_per_coordinate(const Fibre& fb, const Quatd* q) {
  MatrixXd D = MatrixXd::Zero(3 * JM, long(fb.slots.size()));
  const Turns t = turns_by_joint(fb, q);
  for (int m = 0; m < JM; ++m)
    for (const auto& [i, u] : t[size_t(m)]) D.col(i).segment<3>(3 * m) = u;
  return D;
}

// e_j = Log(mean_j^-1 q_j) per modelled joint and, when asked, Jr^-1(e_j): q_j Exp(d) moves e_j
// by Jr^-1(e_j) d.
struct PriorErrors {
  std::array<Vector3d, JM> e;
  std::array<Matrix3d, JM> Jinv;
};
PriorErrors prior_errors(const RotationPrior& p, const Quatd* q, bool jacobian) {
  PriorErrors pe;
  for (int m = 0; m < JM; ++m) {
    pe.e[size_t(m)] = so3::minus(q[m + 1], p.mean[size_t(m + 1)]);
    if (jacobian) pe.Jinv[size_t(m)] = so3::right_jacobian_inverse(pe.e[size_t(m)]);
  }
  return pe;
}

// r_j = W_j e_j, or with a joint covariance r = W e over the stacked e.
void prior_term(const RotationPrior& p, const Quatd* q, VectorXd& r, MatrixXd* J_r_delta) {
  const PriorErrors pe = prior_errors(p, q, J_r_delta != nullptr);
  VectorXd e(3 * JM);
  r.resize(3 * JM);
  if (J_r_delta) J_r_delta->setZero(3 * JM, 3 * JM);
  for (int m = 0; m < JM; ++m) {
    e.segment<3>(3 * m) = pe.e[size_t(m)];
    const Matrix3d W = p.joint() ? Matrix3d::Identity() : p.whiten[size_t(m + 1)];
    r.segment<3>(3 * m) = W * pe.e[size_t(m)];
    if (J_r_delta) J_r_delta->block<3, 3>(3 * m, 3 * m) = W * pe.Jinv[size_t(m)];
  }
  if (!p.joint()) return;
  r = p.joint_whiten.triangularView<Eigen::Lower>() * e;
  if (J_r_delta) *J_r_delta = p.joint_whiten.triangularView<Eigen::Lower>() * *J_r_delta;
}

// One joint's smoothness term between consecutive frames a, b: s = e / sigma, e = Log(q_a^-1 q_b).
// Turning q_b by d on the right moves s by B d = Jr^-1(e) d / sigma, turning q_a by A d =
// -Jl^-1(e) d / sigma = -Jr^-1(-e) d / sigma.
struct SmoothnessJoint {
  Vector3d e, s;
  Matrix3d A, B;
};
SmoothnessJoint smoothness_joint(const Quatd& qa, const Quatd& qb, double sigma, bool jacobian) {
  SmoothnessJoint sj;
  sj.e = so3::minus(qb, qa);
  sj.s = sj.e / sigma;
  if (jacobian) sj.A = -so3::right_jacobian_inverse(Vector3d(-sj.e)) / sigma, sj.B = so3::right_jacobian_inverse(sj.e) / sigma;
  return sj;
}

// The smoothness term of all modelled joints, stacked (J_s_da, J_s_db block-diagonal).
void smoothness_term(const Quatd* qa, const Quatd* qb, double sigma, VectorXd& s, MatrixXd* J_s_da, MatrixXd* J_s_db) {
  s.resize(3 * JM);
  if (J_s_da) J_s_da->setZero(3 * JM, 3 * JM), J_s_db->setZero(3 * JM, 3 * JM);
  for (int m = 0; m < JM; ++m) {
    const SmoothnessJoint sj = smoothness_joint(qa[m + 1], qb[m + 1], sigma, J_s_da != nullptr);
    s.segment<3>(3 * m) = sj.s;
    if (J_s_da) J_s_da->block<3, 3>(3 * m, 3 * m) = sj.A, J_s_db->block<3, 3>(3 * m, 3 * m) = sj.B;
  }
}

double cost_of(const RotationPrior& p, const Quatd* local, int J, int T, double sigma) {
  double c = 0;
  VectorXd r;
#pragma omp parallel for reduction(+ : c) private(r) schedule(static)
  for (int t = 0; t < T; ++t) {
    prior_term(p, local + size_t(t) * J, r, nullptr);
    c += r.squaredNorm();
    if (sigma > 0 && t + 1 < T) {
      smoothness_term(local + size_t(t) * J, local + size_t(t + 1) * J, sigma, r, nullptr, nullptr);
      c += r.squaredNorm();
    }
  }
  return c;
}

// H += sum_j a_j^T M_j b_j and g += sum_j a_j^T v_j, with a_j, b_j the turns of joint j.
void add_quadratic(const Turns& a, const Turns& b, const std::array<Matrix3d, JM>& M, MatrixXd& H) {
  for (int j = 0; j < JM; ++j)
    for (const auto& [k, w] : b[size_t(j)]) {
      const Vector3d Mw = M[size_t(j)] * w;
      for (const auto& [i, u] : a[size_t(j)]) H(i, k) += u.dot(Mw);
    }
}
void add_linear(const Turns& a, const std::array<Vector3d, JM>& v, VectorXd& g) {
  for (int j = 0; j < JM; ++j)
    for (const auto& [i, u] : a[size_t(j)]) g[i] += u.dot(v[size_t(j)]);
}

// The Gauss-Newton system H x = g: diagonal blocks per frame, upper blocks between frames.
struct NormalEquations {
  std::vector<MatrixXd> diag, upper;
  std::vector<VectorXd> g;
};

// One frame's prior term: r = W e, so H += G^T W^T W G and g += G^T W^T W e with G = J_e_z.
// With independent joints that is block-diagonal; with the joint covariance W^T W = C^-1 (P).
void add_prior(const RotationPrior& p, const Quatd* q, const Turns& turns, long n, MatrixXd& H, VectorXd& g) {
  const PriorErrors pe = prior_errors(p, q, true);
  const auto& e = pe.e;
  const auto& Jinv = pe.Jinv;
  if (!p.joint()) {
    std::array<Matrix3d, JM> M;
    std::array<Vector3d, JM> v;
    for (int m = 0; m < JM; ++m) {
      const Matrix3d P = p.whiten[size_t(m + 1)].transpose() * p.whiten[size_t(m + 1)];
      M[size_t(m)] = Jinv[size_t(m)].transpose() * P * Jinv[size_t(m)];
      v[size_t(m)] = Jinv[size_t(m)].transpose() * (P * e[size_t(m)]);
    }
    add_quadratic(turns, turns, M, H);
    add_linear(turns, v, g);
    return;
  }
  MatrixXd PG = MatrixXd::Zero(3 * JM, n);  // C^-1 G, built from G's few entries per column
  VectorXd E(3 * JM);
  for (int m = 0; m < JM; ++m) E.segment<3>(3 * m) = e[size_t(m)];
  const VectorXd Pe = p.joint_precision * E;
  for (int m = 0; m < JM; ++m)
    for (const auto& [i, u] : turns[size_t(m)]) PG.col(i).noalias() += p.joint_precision.middleCols<3>(3 * m) * (Jinv[size_t(m)] * u);
  for (int m = 0; m < JM; ++m)
    for (const auto& [i, u] : turns[size_t(m)]) {
      const Vector3d Gu = Jinv[size_t(m)] * u;
      H.row(i).noalias() += Gu.transpose() * PG.middleRows<3>(3 * m);
      g[i] += Gu.dot(Pe.segment<3>(3 * m));
    }
}

NormalEquations normal_equations(const Fibre& fb, const RotationPrior& p, const Quatd* local, int J, int T, double sigma) {
  const long n = long(fb.slots.size());
  NormalEquations ne;
  ne.diag.assign(size_t(T), MatrixXd::Zero(n, n));
  ne.upper.assign(size_t(std::max(T - 1, 0)), MatrixXd::Zero(n, n));
  ne.g.assign(size_t(T), VectorXd::Zero(n));
  std::vector<Turns> turns(static_cast<size_t>(T));
#pragma omp parallel for schedule(static)
  for (int t = 0; t < T; ++t) {
    turns[size_t(t)] = turns_by_joint(fb, local + size_t(t) * J);
    add_prior(p, local + size_t(t) * J, turns[size_t(t)], n, ne.diag[size_t(t)], ne.g[size_t(t)]);
  }
  if (sigma <= 0) return ne;
  // The smoothness terms (smoothness_joint); edges of one parity touch disjoint frames: race-free.
  for (int parity = 0; parity < 2; ++parity) {
#pragma omp parallel for schedule(static)
    for (int t = parity; t < T - 1; t += 2) {
      const Quatd* qa = local + size_t(t) * J;
      const Quatd* qb = local + size_t(t + 1) * J;
      std::array<Matrix3d, JM> AA, BB, AB;
      std::array<Vector3d, JM> As, Bs;
      for (int m = 0; m < JM; ++m) {
        const SmoothnessJoint sj = smoothness_joint(qa[m + 1], qb[m + 1], sigma, true);
        AA[size_t(m)] = sj.A.transpose() * sj.A, BB[size_t(m)] = sj.B.transpose() * sj.B, AB[size_t(m)] = sj.A.transpose() * sj.B;
        As[size_t(m)] = sj.A.transpose() * sj.e / sigma, Bs[size_t(m)] = sj.B.transpose() * sj.e / sigma;
      }
      const Turns& ta = turns[size_t(t)];
      const Turns& tb = turns[size_t(t + 1)];
      add_quadratic(ta, ta, AA, ne.diag[size_t(t)]);
      add_quadratic(tb, tb, BB, ne.diag[size_t(t + 1)]);
      add_quadratic(ta, tb, AB, ne.upper[size_t(t)]);
      add_linear(ta, As, ne.g[size_t(t)]);
      add_linear(tb, Bs, ne.g[size_t(t + 1)]);
    }
  }
  return ne;
}

// One side of the elimination: the blocks of frames `from` ... `to` (stepping by `dir`) with the
// frames before them folded in, S_t = H_tt - V^T V and y_t = g_t - V^T L^-1 y_prev, where
// V = L_prev^-1 C and C the coupling block (U forward, U^T backward). false: not positive definite.
bool eliminate(const NormalEquations& ne, double lambda, long from, long to, int dir, std::vector<Eigen::LLT<MatrixXd>>& S,
               std::vector<VectorXd>& y) {
  for (long t = from;; t += dir) {
    MatrixXd St = ne.diag[size_t(t)];
    St.diagonal().array() += lambda * (1.0 + ne.diag[size_t(t)].diagonal().array());
    y[size_t(t)] = ne.g[size_t(t)];
    if (t != from) {
      const long p = t - dir;
      const MatrixXd C = dir > 0 ? ne.upper[size_t(p)] : MatrixXd(ne.upper[size_t(t)].transpose());
      const MatrixXd V = S[size_t(p)].matrixL().solve(C);
      St.selfadjointView<Eigen::Lower>().rankUpdate(V.transpose(), -1.0);
      St.triangularView<Eigen::StrictlyUpper>() = St.transpose();
      y[size_t(t)].noalias() -= V.transpose() * S[size_t(p)].matrixL().solve(y[size_t(p)]);
    }
    S[size_t(t)].compute(St);
    if (S[size_t(t)].info() != Eigen::Success) return false;
    if (t == to) return true;
  }
}

// Solves (H + lambda diag(1 + H_ii)) x = g, H block-tridiagonal, by block elimination from both
// ends at once (the two halves in parallel) to a 2 x 2 block system in the middle, then
// substitution outwards; false when a block is not positive definite.
bool solve_damped(const NormalEquations& ne, double lambda, std::vector<VectorXd>& x) {
  const long T = long(ne.diag.size());
  std::vector<Eigen::LLT<MatrixXd>> S(static_cast<size_t>(T));
  std::vector<VectorXd> y(static_cast<size_t>(T));
  x.assign(size_t(T), VectorXd());
  if (T == 1) {
    if (!eliminate(ne, lambda, 0, 0, 1, S, y)) return false;
    x[0] = S[0].solve(y[0]);
    return true;
  }
  const long m = (T - 1) / 2;  // frames 0..m forward, T-1..m+1 backward
  bool ok[2] = {true, true};
#pragma omp parallel sections
  {
#pragma omp section
    ok[0] = eliminate(ne, lambda, 0, m, 1, S, y);
#pragma omp section
    ok[1] = eliminate(ne, lambda, T - 1, m + 1, -1, S, y);
  }
  if (!ok[0] || !ok[1]) return false;
  const long n = ne.diag[0].rows();
  MatrixXd M(2 * n, 2 * n);
  M.topLeftCorner(n, n) = S[size_t(m)].reconstructedMatrix();
  M.bottomRightCorner(n, n) = S[size_t(m + 1)].reconstructedMatrix();
  M.topRightCorner(n, n) = ne.upper[size_t(m)];
  M.bottomLeftCorner(n, n) = ne.upper[size_t(m)].transpose();
  VectorXd b(2 * n);
  b << y[size_t(m)], y[size_t(m + 1)];
  const Eigen::LLT<MatrixXd> mid(M);
  if (mid.info() != Eigen::Success) return false;
  const VectorXd xm = mid.solve(b);
  x[size_t(m)] = xm.head(n), x[size_t(m + 1)] = xm.tail(n);
  for (long t = m - 1; t >= 0; --t) x[size_t(t)] = S[size_t(t)].solve(VectorXd(y[size_t(t)] - ne.upper[size_t(t)] * x[size_t(t + 1)]));
  for (long t = m + 2; t < T; ++t)
    x[size_t(t)] = S[size_t(t)].solve(VectorXd(y[size_t(t)] - ne.upper[size_t(t - 1)].transpose() * x[size_t(t - 1)]));
  return true;
}

}  // namespace

FibrePriorFitResult fit_fibre_to_prior(const Skeleton& s, Quatd* local, int T, const RotationPrior& prior, const FibrePriorFitOptions& o) {
  FibrePriorFitResult res;
  const Fibre fb = fibre_of(s);
  const int J = s.size();
  res.initial_cost = res.final_cost = cost_of(prior, local, J, T, o.smoothing);
  res.converged = true;
  if (fb.slots.empty() || T <= 0) return res;
  res.converged = false;
  std::vector<Quatd> trial(local, local + size_t(T) * J);
  std::vector<VectorXd> x;
  double lambda = 1e-4;
  bool fresh = false;  // ne is at the current rotations (a rejected step keeps it)
  NormalEquations ne;
  for (int it = 0; it < o.iterations && lambda < 1e12; ++it) {
    if (!fresh) ne = normal_equations(fb, prior, local, J, T, o.smoothing), fresh = true;
    if (!solve_damped(ne, lambda, x)) {
      lambda *= 10;
      continue;
    }
#pragma omp parallel for schedule(static)
    for (int t = 0; t < T; ++t) {
      std::copy_n(local + size_t(t) * J, J, &trial[size_t(t) * J]);
      move_in_fibre(fb, VectorXd(-x[size_t(t)]), &trial[size_t(t) * J]);
    }
    const double c = cost_of(prior, trial.data(), J, T, o.smoothing);
    if (c < res.final_cost) {
      std::copy(trial.begin(), trial.end(), local);
      const double decrease = (res.final_cost - c) / res.final_cost;
      res.final_cost = c, lambda = std::max(1e-8, lambda * 0.3), fresh = false, ++res.accepted_steps;
      // Converged by Ceres' default function tolerance (1e-6), where Ceres would stop; the steps
      // may go on to polish, which can only lower the cost further.
      res.converged = res.converged || decrease < 1e-6;
      if (decrease < o.function_tolerance) break;
    } else {
      lambda *= 10;
    }
  }
  // No step lowers the cost even at the largest damping: the fit sits at a minimum.
  if (lambda >= 1e12) res.converged = true;
  return res;
}

FibrePriorModel fibre_prior_model(const Skeleton& s, const Quatd* local, int T, const RotationPrior& prior, double smoothing) {
  const Fibre fb = fibre_of(s);
  const int J = s.size();
  const long n = long(fb.slots.size()), R = 3 * JM;
  const int edges = smoothing > 0 ? std::max(T - 1, 0) : 0;
  FibrePriorModel m;
  m.r.resize(R * (T + edges));
  m.J_r_z = MatrixXd::Zero(m.r.size(), n * T);
  VectorXd r;
  MatrixXd Ja, Jb;
  for (int t = 0; t < T; ++t) {
    prior_term(prior, local + size_t(t) * J, r, &Ja);
    m.r.segment(R * t, R) = r;
    m.J_r_z.block(R * t, n * t, R, n) = Ja * turns_per_coordinate(fb, local + size_t(t) * J);
  }
  for (int t = 0; t < edges; ++t) {
    smoothness_term(local + size_t(t) * J, local + size_t(t + 1) * J, smoothing, r, &Ja, &Jb);
    m.r.segment(R * (T + t), R) = r;
    m.J_r_z.block(R * (T + t), n * t, R, n) = Ja * turns_per_coordinate(fb, local + size_t(t) * J);
    m.J_r_z.block(R * (T + t), n * (t + 1), R, n) = Jb * turns_per_coordinate(fb, local + size_t(t + 1) * J);
  }
  return m;
}

}  // namespace nrmf
