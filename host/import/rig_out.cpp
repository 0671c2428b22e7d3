// The result on the source rig: resampled to the source's frame times, rotations through the
// alignment's inverse and the source's world axes, the root moved so the pelvis lands on the
// result's, Euler channels in each joint's own order kept continuous (DESIGN §3).
#include "host/import/rig_out.hpp"

#include <algorithm>
#include <cmath>

#include "kernels/error.hpp"

namespace nrmf {

using Eigen::Vector3d;

namespace {

// The result's root and locals at fractional frame `tau`, clamped to its span.
void sample(const Motion& m, double tau, Vector3d& root, std::vector<Quatd>& local) {
  const int J = m.joints();
  tau = std::clamp(tau, 0.0, double(m.frames - 1));
  const int lo = std::min(int(std::floor(tau)), m.frames - 1), hi = std::min(lo + 1, m.frames - 1);
  const double w = tau - lo;
  root = (1 - w) * m.root[size_t(lo)] + w * m.root[size_t(hi)];
  for (int j = 0; j < J; ++j) local[size_t(j)] = so3::slerp(m.rotation(lo, j), m.rotation(hi, j), w);
}

// Index of each channel among a joint's rotation channels, or -1 when it has not exactly three.
bool euler_order(const bvh::Joint& jt, so3::EulerOrder& order) {
  std::string s;
  for (bvh::Channel c : jt.channels)
    if (int(c) >= 3) s += char('X' + int(c) - 3);
  return s.size() == 3 && so3::EulerOrder::parse(s, order);
}

}  // namespace

RigOutput onto_source_rig(const bvh::File& source, const Imported& imported, const Motion& result, const RigOutOptions& o) {
  const SourceProfile& p = imported.profile;
  const int J = kCanonicalJoints, S = int(source.joints.size());
  if (result.joints() != J || result.frames < 1) throw Error("rig output: the result must be a canonical motion of at least one frame");
  // The source joint each non-virtual canonical joint drives (virtual ones follow their parent).
  std::vector<int> canonical_of(size_t(S), -1);
  std::array<int, J> a{}, b{};
  for (int j = 0; j < J; ++j) {
    a[j] = source.index_of(p.map[j].joint);
    b[j] = p.map[j].midpoint_to.empty() ? a[j] : source.index_of(p.map[j].midpoint_to);
    if (a[j] < 0 || b[j] < 0) throw Error("rig output: the source lacks mapped joint '" + p.map[j].joint + "'");
    if (p.map[j].midpoint_to.empty() && canonical_of[size_t(a[j])] < 0) canonical_of[size_t(a[j])] = j;
  }
  const int pelvis = a[0];
  const Quatd axes = so3::quat_from_matrix(p.axes), axes_inv = so3::inverse(axes);
  const double unit = p.metres_per_unit, frame_time = snapped_frame_time(source.frame_time);
  const int nc = source.channel_count();
  const std::vector<int> first = source.first_channel();
  std::vector<so3::EulerOrder> order(static_cast<size_t>(S));
  std::vector<bool> rotates(static_cast<size_t>(S)), written(static_cast<size_t>(S));
  for (int s = 0; s < S; ++s) rotates[size_t(s)] = euler_order(source.joints[size_t(s)], order[size_t(s)]);

  RigOutput out;
  out.file = source;
  const double start = o.new_motion ? 0.0 : imported.start_time;
  if (o.new_motion) {
    out.file.frames = int(std::floor((result.frames - 1) / result.fps / frame_time + 1e-6)) + 1;
    out.file.values.resize(size_t(out.file.frames) * nc);
    for (int f = 0; f < out.file.frames; ++f) std::copy_n(source.values.begin(), nc, out.file.values.begin() + ptrdiff_t(f) * nc);
  }
  std::vector<Quatd> local(J), C(J), r(static_cast<size_t>(S)), G(static_cast<size_t>(S));
  std::vector<Vector3d> P(J), t(static_cast<size_t>(S)), X(static_cast<size_t>(S));
  std::vector<Vector3d> prev(size_t(S), Vector3d::Zero());
  Vector3d root;
  for (int f = 0; f < out.file.frames; ++f) {
    // Source frames outside the result's span (CMU's synthetic first frame) stay as they were.
    const double tau = (f * frame_time - start) * result.fps;
    if (tau < -1e-6 || tau > result.frames - 1 + 1e-6) continue;
    if (tau <= o.changed_from + 1e-6 || tau >= o.changed_to - 1e-6) continue;
    sample(result, tau, root, local);
    forward_kinematics(result.skeleton, 1, &root, local.data(), P.data(), C.data());
    bvh::evaluate(out.file, f, r.data(), t.data());
    // Globals in nrmf's world, file order (parents first): mapped joints from the result, the rest
    // from their own channels.
    for (int s = 0; s < S; ++s) {
      const int par = source.joints[size_t(s)].parent, c = canonical_of[size_t(s)];
      const bool set = c >= 0 && rotates[size_t(s)];
      written[size_t(s)] = set;
      if (set)
        G[size_t(s)] = (C[size_t(c)] * so3::inverse(imported.alignment[size_t(c)])).normalized();
      else
        G[size_t(s)] = par < 0 ? axes * r[size_t(s)] : G[size_t(par)] * r[size_t(s)];
      if (set) r[size_t(s)] = par < 0 ? axes_inv * G[size_t(s)] : so3::inverse(G[size_t(par)]) * G[size_t(s)];
      X[size_t(s)] = par < 0 ? Vector3d(p.axes * (t[size_t(s)] * unit))
                             : Vector3d(X[size_t(par)] + so3::act(G[size_t(par)], Vector3d(t[size_t(s)] * unit)));
    }
    // One shift puts the pelvis on the result's root; it moves every joint rigidly.
    const Vector3d shift = P[0] - X[size_t(pelvis)];
    const int root_joint = 0;
    t[root_joint] += p.axes.transpose() * shift / unit;
    for (auto& x : X) x += shift;
    for (int j = 0; j < J; ++j) {
      const double e = (0.5 * (X[size_t(a[j])] + X[size_t(b[j])]) - P[size_t(j)]).norm();
      if (e > out.worst_residual_m) out.worst_residual_m = e, out.worst_joint = j;
    }
    double* v = &out.file.values[size_t(f) * nc];
    for (int s = 0; s < S; ++s) {
      const bvh::Joint& jt = source.joints[size_t(s)];
      Vector3d e = Vector3d::Zero();
      if (written[size_t(s)]) {
        e = so3::euler_from_matrix(order[size_t(s)], so3::matrix_from_quat(r[size_t(s)])) * (180.0 / M_PI);
        if (f > 0)
          for (int k = 0; k < 3; ++k) e[k] += 360.0 * std::round((prev[size_t(s)][k] - e[k]) / 360.0);
        prev[size_t(s)] = e;
      }
      int k = 0;
      for (size_t c = 0; c < jt.channels.size(); ++c) {
        const int ch = int(jt.channels[c]);
        double& x = v[first[size_t(s)] + int(c)];
        if (ch < 3 && s == root_joint) x = t[root_joint][ch];
        if (ch >= 3 && written[size_t(s)]) x = e[k++];
      }
    }
  }
  return out;
}

}  // namespace nrmf
