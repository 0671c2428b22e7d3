// Retargeting by per-joint rest-pose alignment: swing-only fits of the reference pose to the
// canonical T-pose directions (Kabsch where a joint has several children), DESIGN §3.
#include "host/import/retarget.hpp"

#include <Eigen/SVD>
#include <cmath>

#include "kernels/error.hpp"

namespace nrmf {

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

// One frame of source FK with explicit per-joint local rotation and translation.
void fk_frame(const bvh::File& f, const Quatd* r, const Vector3d* t, double scale, Quatd* G, Vector3d* P) {
  for (size_t j = 0; j < f.joints.size(); ++j) {
    const int p = f.joints[j].parent;
    if (p < 0) {
      G[j] = r[j];
      P[j] = t[j] * scale;
    } else {
      G[j] = G[p] * r[j];
      P[j] = P[p] + so3::act(G[p], Vector3d(t[j] * scale));
    }
  }
}

int source_index(const bvh::File& f, const std::string& name) {
  const int i = f.index_of(name);
  if (i < 0) throw Error("retarget: source joint '" + name + "' is missing");
  return i;
}

// Smallest rotation taking unit vector a onto unit vector b.
Matrix3d min_rotation(const Vector3d& a, const Vector3d& b) {
  const Vector3d axis = a.cross(b);
  const double s = axis.norm(), c = a.dot(b);
  if (s < 1e-12) {
    if (c > 0) return Matrix3d::Identity();
    // Opposite vectors: half turn about any axis perpendicular to a.
    Vector3d perp = a.unitOrthogonal();
    return so3::exp<double>(perp * M_PI);
  }
  return so3::exp<double>(axis / s * std::atan2(s, c));
}

double angle_between(const Vector3d& a, const Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

// Functional hinge axes (knees, elbows): the mean rotation vector of the hinge's local rotation,
// made perpendicular to the bone, should point along the convention axis: +X for knees (flexion
// folds the shin back), -Y / +Y for the left / right elbow (the forearm folds forward from the
// T-pose). Twisting the upper and lower segment together about the bone conjugates the hinge
// rotation and turns its axis; this fixes limb twist from the motion itself, whatever the
// reference pose did.
struct HingeCalibration {
  int hinge;
  double twist;  // radians about the bone direction
  bool applied;  // false when the hinge barely moves and its axis is not defined
};

std::vector<HingeCalibration> calibrate_hinges(const std::vector<Quatd>& C, int T) {
  static const struct {
    int hinge;
    Vector3d target;
  } hinges[] = {{4, Vector3d::UnitX()}, {5, Vector3d::UnitX()}, {18, -Vector3d::UnitY()}, {19, Vector3d::UnitY()}};
  const Skeleton& canon = canonical_body();
  const auto& dirs = canonical_rest_directions();
  const int J = kCanonicalJoints;
  std::vector<HingeCalibration> out;
  for (const auto& h : hinges) {
    Vector3d mean = Vector3d::Zero();
    const int parent = canon.parents[h.hinge];
    for (int t = 0; t < T; ++t) mean += so3::log_quat(C[size_t(t) * J + parent].conjugate() * C[size_t(t) * J + h.hinge]);
    if (T > 0) mean /= T;
    const Vector3d& b = dirs[h.hinge];
    const Vector3d a = mean - mean.dot(b) * b;
    // Below ~3 degrees of mean flexion the axis direction is noise.
    if (a.norm() < 0.05) {
      out.push_back({h.hinge, 0.0, false});
      continue;
    }
    const Vector3d an = a.normalized();
    const double angle = std::atan2(b.dot(an.cross(h.target)), an.dot(h.target));
    out.push_back({h.hinge, -angle, true});
  }
  return out;
}

}  // namespace

Matrix3d kabsch(const std::vector<Vector3d>& d, const std::vector<Vector3d>& u, const std::vector<double>& w) {
  Matrix3d M = Matrix3d::Zero();
  for (size_t k = 0; k < d.size(); ++k) M += w[k] * u[k] * d[k].transpose();
  Eigen::JacobiSVD<Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d D = Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

SourceFk source_fk(const bvh::File& f, const std::vector<int>& frames, double scale) {
  SourceFk out;
  out.frames = int(frames.size());
  out.joints = int(f.joints.size());
  out.global.resize(size_t(out.frames) * out.joints);
  out.position.resize(size_t(out.frames) * out.joints);
#pragma omp parallel
  {
    std::vector<Quatd> r(out.joints);
    std::vector<Vector3d> t(out.joints);
#pragma omp for schedule(static)
    for (int i = 0; i < out.frames; ++i) {
      bvh::evaluate(f, frames[i], r.data(), t.data());
      fk_frame(f, r.data(), t.data(), scale, &out.global[size_t(i) * out.joints], &out.position[size_t(i) * out.joints]);
    }
  }
  return out;
}

SourceFk source_rest_fk(const bvh::File& f, double scale) {
  SourceFk out;
  out.frames = 1;
  out.joints = int(f.joints.size());
  std::vector<Quatd> r(out.joints);
  std::vector<Vector3d> t(out.joints);
  for (int j = 0; j < out.joints; ++j) t[j] = f.joints[j].offset;
  out.global.resize(out.joints);
  out.position.resize(out.joints);
  fk_frame(f, r.data(), t.data(), scale, out.global.data(), out.position.data());
  return out;
}

void rotate_world(SourceFk& fk, const Eigen::Matrix3d& axes) {
  if (axes.isIdentity()) return;
  const Quatd a = so3::quat_from_matrix(axes);
  for (auto& g : fk.global) g = a * g;
  for (auto& p : fk.position) p = axes * p;
}

std::vector<Vector3d> mapped_positions(const SourceProfile& p, const bvh::File& f, const SourceFk& fk) {
  std::array<int, kCanonicalJoints> a{}, b{};
  for (int j = 0; j < kCanonicalJoints; ++j) {
    a[j] = source_index(f, p.map[j].joint);
    b[j] = p.map[j].midpoint_to.empty() ? a[j] : source_index(f, p.map[j].midpoint_to);
  }
  std::vector<Vector3d> out(size_t(fk.frames) * kCanonicalJoints);
  for (int t = 0; t < fk.frames; ++t)
    for (int j = 0; j < kCanonicalJoints; ++j) {
      const Vector3d* P = &fk.position[size_t(t) * fk.joints];
      out[size_t(t) * kCanonicalJoints + j] = 0.5 * (P[a[j]] + P[b[j]]);
    }
  return out;
}

int most_neutral_frame(const std::vector<Vector3d>& mapped, int frames) {
  // Upper and lower limb segments should hang straight down, the trunk should point up.
  static const int down[][2] = {{1, 4}, {4, 7}, {2, 5}, {5, 8}, {16, 18}, {18, 20}, {17, 19}, {19, 21}};
  const Vector3d up = Vector3d::UnitY();
  int best = 0;
  double best_score = 1e300;
  for (int t = 0; t < frames; ++t) {
    const Vector3d* P = &mapped[size_t(t) * kCanonicalJoints];
    double s = angle_between(P[12] - P[0], up);
    for (const auto& b : down) s += angle_between(P[b[1]] - P[b[0]], -up);
    if (s < best_score) {
      best_score = s;
      best = t;
    }
  }
  return best;
}

Retargeted retarget(const SourceProfile& p, const bvh::File& f, const SourceFk& fk, const SourceFk& ref) {
  const Skeleton& canon = canonical_body();
  const auto& dirs = canonical_rest_directions();
  const int J = kCanonicalJoints;
  const auto kids = canon.children();
  std::array<int, J> src{};
  std::array<bool, J> virt{};
  for (int j = 0; j < J; ++j) {
    src[j] = source_index(f, p.map[j].joint);
    virt[j] = !p.map[j].midpoint_to.empty();
  }

  // Canonical global frames F_j of the reference pose: the root faces the reference heading with
  // Y up; every other joint is its parent's frame swung (no twist) onto its children's directions.
  Retargeted out;
  if (p.reference == ReferencePose::Identity) {
    for (auto& a : out.alignment) a = Quatd::identity();
  } else if (p.reference == ReferencePose::Fixed) {
    out.alignment = p.fixed_alignment;
  } else {
    const std::vector<Vector3d> Pr = mapped_positions(p, f, ref);
    std::array<Matrix3d, J> F;
    Vector3d left = Pr[1] - Pr[2];
    left.y() = 0;
    if (left.norm() < 1e-9) throw Error("retarget: reference pose has coincident hips");
    left.normalize();
    F[0].col(0) = left;
    F[0].col(1) = Vector3d::UnitY();
    F[0].col(2) = left.cross(Vector3d::UnitY());
    for (int j = 1; j < J; ++j) {
      const Matrix3d& Fp = F[canon.parents[j]];
      std::vector<Vector3d> d, u;
      std::vector<double> w;
      for (int k : kids[j]) {
        const Vector3d v = Pr[k] - Pr[j];
        if (v.norm() < 1e-6) continue;  // zero-length bones carry no direction
        d.push_back(dirs[k]);
        u.push_back(Fp.transpose() * v.normalized());
        w.push_back(v.norm());
      }
      if (virt[j] || d.empty())
        F[j] = Fp;
      else if (d.size() == 1)
        F[j] = Fp * min_rotation(d[0], u[0]);
      else
        F[j] = Fp * kabsch(d, u, w);
    }
    for (int j = 0; j < J; ++j) {
      const Matrix3d G = so3::matrix_from_quat(ref.global[src[j]]);
      out.alignment[j] = so3::quat_from_matrix(Matrix3d(G.transpose() * F[j]));
    }
  }

  // Canonical globals over the motion, then the hinge calibration, locals and least-squares offsets.
  const int T = fk.frames;
  const std::vector<Vector3d> P = mapped_positions(p, f, fk);
  std::vector<Quatd> C(size_t(T) * J);
  auto globals = [&] {
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < J; ++j) {
        Quatd& c = C[size_t(t) * J + j];
        c = virt[j] ? C[size_t(t) * J + canon.parents[j]] : (fk.global[size_t(t) * fk.joints + src[j]] * out.alignment[j]).normalized();
      }
  };
  globals();
  if (p.reference == ReferencePose::ZeroRotation || p.reference == ReferencePose::NeutralFrame) {
    for (const HingeCalibration& h : calibrate_hinges(C, T)) {
      out.hinge_twist[h.hinge] = h.twist;
      if (!h.applied) continue;
      const Quatd q = so3::exp_quat<double>(dirs[h.hinge] * h.twist);
      out.alignment[canon.parents[h.hinge]] = out.alignment[canon.parents[h.hinge]] * q;
      out.alignment[h.hinge] = out.alignment[h.hinge] * q;
      // A leaf beyond the hinge (the hand) turns with its segment, so its local rotation keeps
      // the source's meaning instead of absorbing the twist.
      for (int c : kids[h.hinge])
        if (kids[c].empty()) out.alignment[c] = out.alignment[c] * q;
    }
    globals();
  }
  out.skeleton = canon;
  out.skeleton.offsets[0].setZero();
  for (int j = 1; j < J; ++j) {
    Vector3d sum = Vector3d::Zero();
    const int pj = canon.parents[j];
    for (int t = 0; t < T; ++t) sum += so3::act(C[size_t(t) * J + pj].conjugate(), Vector3d(P[size_t(t) * J + j] - P[size_t(t) * J + pj]));
    out.skeleton.offsets[j] = T > 0 ? Vector3d(sum / T) : Vector3d::Zero();
  }
  out.root.resize(T);
  out.local.resize(size_t(T) * J);
  for (int t = 0; t < T; ++t) {
    out.root[t] = P[size_t(t) * J];
    for (int j = 0; j < J; ++j) {
      const Quatd& c = C[size_t(t) * J + j];
      out.local[size_t(t) * J + j] =
          so3::canonical_hemisphere(j == 0 ? c : (C[size_t(t) * J + canon.parents[j]].conjugate() * c).normalized());
    }
  }
  return out;
}

}  // namespace nrmf
