// LaFAN1's official protocol, step for step (lafan1_protocol.hpp); each function names the part of
// the official benchmark (extract.py, utils.py, benchmarks.py) whose arithmetic it repeats.
#include "host/benchmark/lafan1_protocol.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "kernels/error.hpp"

namespace nrmf::benchmark {

using Eigen::Vector3d;

namespace {

// utils.normalize / quat_normalize: the division keeps the official 1e-8 in the denominator.
Quatd official_normalize(const Quatd& q) {
  const double n = q.norm() + 1e-8;
  return {q.w / n, q.x / n, q.y / n, q.z / n};
}

}  // namespace

std::vector<Lafan1File> find_lafan1_files(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error("--lafan1 " + dir + ": not a folder");
  std::vector<Lafan1File> out;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec) || it->path().extension() != ".bvh") continue;
    const std::string stem = it->path().stem().string();
    const size_t cut = stem.rfind('_');
    if (cut == std::string::npos || stem.compare(cut + 1, 7, "subject") != 0) continue;
    out.push_back({it->path().string(), stem, stem.substr(cut + 1)});
  }
  if (ec) throw Error("--lafan1 " + dir + ": " + ec.message());
  if (out.empty()) throw Error("--lafan1 " + dir + ": no LaFAN1 file (THEME_subjectN.bvh) in it");
  std::sort(out.begin(), out.end(), [](const Lafan1File& a, const Lafan1File& b) { return a.name < b.name; });
  return out;
}

Lafan1Anim lafan1_anim(const bvh::File& f) {
  Lafan1Anim a;
  std::vector<int> anim_of(f.joints.size(), -1);
  for (size_t s = 0; s < f.joints.size(); ++s) {
    const bvh::Joint& jt = f.joints[s];
    if (jt.end_site) continue;
    anim_of[s] = a.joints();
    a.names.push_back(jt.name);
    a.parents.push_back(jt.parent < 0 ? -1 : anim_of[size_t(jt.parent)]);
    a.offsets.push_back(jt.offset);
    a.file_joint.push_back(int(s));
  }
  const int J = a.joints(), S = int(f.joints.size());
  a.frames = f.frames;
  a.root.resize(size_t(f.frames));
  a.local.resize(size_t(f.frames) * J);
  std::vector<Quatd> r(static_cast<size_t>(S));
  std::vector<Vector3d> t(static_cast<size_t>(S));
  for (int k = 0; k < f.frames; ++k) {
    bvh::evaluate(f, k, r.data(), t.data());
    a.root[size_t(k)] = t[size_t(a.file_joint[0])];
    for (int j = 0; j < J; ++j) a.local[size_t(k) * J + j] = r[size_t(a.file_joint[size_t(j)])];
  }
  keep_sign_continuity(a.local, a.frames, J);
  return a;
}

void keep_sign_continuity(std::vector<Quatd>& local, int frames, int joints) {
  for (int k = 1; k < frames; ++k)
    for (int j = 0; j < joints; ++j) {
      Quatd& q = local[size_t(k) * joints + j];
      if (q.dot(local[size_t(k - 1) * joints + j]) < 0) q = q.negated();
    }
}

Vector3d WindowFrame::root(const Vector3d& p) const { return so3::act(so3::inverse(facing), Vector3d(p - shift)); }
Quatd WindowFrame::root_rotation(const Quatd& q) const { return so3::inverse(facing) * q; }

std::vector<int> window_starts(int frames, int length, int offset) {
  std::vector<int> out;
  for (int i = 0; i + length < frames; i += offset) out.push_back(i);
  return out;
}

Lafan1Window lafan1_window(const Lafan1Anim& a, int start, int length, int n_past) {
  if (start < 0 || start + length > a.frames || n_past < 1 || n_past > length)
    throw Error("lafan1: window " + std::to_string(start) + "+" + std::to_string(length) + " outside the clip's " +
                std::to_string(a.frames) + " frames");
  const int J = a.joints();
  Lafan1Window w;
  w.start = start, w.frames = length;
  // extract.get_lafan1_set: the root's mean XZ over the window.
  for (int k = 0; k < length; ++k) w.frame.shift += a.root[size_t(start + k)];
  w.frame.shift /= double(length);
  w.frame.shift.y() = 0;
  // utils.rotate_at_frame: the root's +Y at the last context frame, flattened, turned onto +X.
  Vector3d forward = so3::act(a.local[size_t(start + n_past - 1) * J], Vector3d(Vector3d::UnitY()));
  forward.y() = 0;
  forward /= forward.norm() + 1e-8;
  const Vector3d x = Vector3d::UnitX(), c = x.cross(forward);
  w.frame.facing = official_normalize({std::sqrt(x.squaredNorm() * forward.squaredNorm()) + x.dot(forward), c.x(), c.y(), c.z()});
  w.root.resize(size_t(length));
  w.local.assign(a.local.begin() + long(start) * J, a.local.begin() + long(start + length) * J);
  for (int k = 0; k < length; ++k) {
    w.root[size_t(k)] = w.frame.root(a.root[size_t(start + k)]);
    w.local[size_t(k) * J] = w.frame.root_rotation(w.local[size_t(k) * J]);
  }
  return w;
}

void lafan1_fk(const std::vector<int>& parents, const std::vector<Vector3d>& offsets, int frames, const Vector3d* root, const Quatd* local,
               Quatd* G, Vector3d* P) {
  const int J = int(parents.size());
  for (int k = 0; k < frames; ++k) {
    const size_t b = size_t(k) * J;
    G[b] = local[b], P[b] = root[k];
    for (int j = 1; j < J; ++j) {
      const int p = parents[size_t(j)];
      G[b + j] = G[b + p] * local[b + j];
      P[b + j] = P[b + p] + so3::act(G[b + p], offsets[size_t(j)]);
    }
  }
}

void Lafan1StatsBuilder::add(const Lafan1Anim& a, int window, int offset, int n_past) {
  const int J = a.joints();
  if (offsets_.empty()) {
    offsets_ = a.offsets, parents_ = a.parents;
    sum_.assign(size_t(3 * J), 0.0), sum_sq_.assign(size_t(3 * J), 0.0);
  } else if (a.parents != parents_) {
    throw Error("lafan1: the training files' skeletons differ");
  }
  std::vector<Quatd> G(size_t(window) * J);
  std::vector<Vector3d> P(size_t(window) * J);
  for (int s : window_starts(a.frames, window, offset)) {
    const Lafan1Window w = lafan1_window(a, s, window, n_past);
    lafan1_fk(a.parents, a.offsets, window, w.root.data(), w.local.data(), G.data(), P.data());
    for (int k = 0; k < window; ++k)
      for (int j = 0; j < J; ++j)
        for (int d = 0; d < 3; ++d) {
          const double v = P[size_t(k) * J + j][d];
          sum_[size_t(3 * j + d)] += v, sum_sq_[size_t(3 * j + d)] += v * v;
        }
    ++windows_, samples_ += size_t(window);
  }
}

Lafan1Stats Lafan1StatsBuilder::finish() const {
  if (samples_ == 0) throw Error("lafan1: no training window (the training actors' files are shorter than a window, or missing)");
  Lafan1Stats s;
  s.offsets = offsets_, s.parents = parents_, s.windows = windows_;
  for (size_t d = 0; d < sum_.size(); ++d) {
    const double m = sum_[d] / double(samples_);
    s.mean.push_back(m);
    s.stddev.push_back(std::sqrt(std::max(0.0, sum_sq_[d] / double(samples_) - m * m)));
  }
  return s;
}

Transition zero_velocity(const Lafan1Window& w, int J, int n_past, int gap) {
  Transition t;
  for (int k = 0; k < gap; ++k) {
    t.root.push_back(w.root[size_t(n_past - 1)]);
    t.local.insert(t.local.end(), w.local.begin() + long(n_past - 1) * J, w.local.begin() + long(n_past) * J);
  }
  return t;
}

Quatd lafan1_slerp(const Quatd& x, const Quatd& y_in, double a) {
  double len = x.dot(y_in);
  Quatd y = y_in;
  if (len < 0) len = -len, y = y.negated();
  double a0 = 1 - a, a1 = a;
  if (1.0 - len >= 0.01) {
    const double omega = std::acos(len), s = std::sin(omega);
    a0 = std::sin((1 - a) * omega) / s, a1 = std::sin(a * omega) / s;
  }
  return {a0 * x.w + a1 * y.w, a0 * x.x + a1 * y.x, a0 * x.y + a1 * y.y, a0 * x.z + a1 * y.z};
}

Transition interpolation(const Lafan1Window& w, int J, int n_past, int gap) {
  // utils.interpolate_local between the last context frame and the keyframe, without its two ends.
  const int s = n_past - 1, e = n_past + gap;
  Transition t;
  for (int k = 1; k <= gap; ++k) {
    const double a = double(k) / double(gap + 1);
    t.root.push_back(w.root[size_t(s)] + a * (w.root[size_t(e)] - w.root[size_t(s)]));
    for (int j = 0; j < J; ++j)
      t.local.push_back(official_normalize(
          lafan1_slerp(official_normalize(w.local[size_t(s) * J + j]), official_normalize(w.local[size_t(e) * J + j]), a)));
  }
  return t;
}

std::pair<double, double> score_transition(const Transition& pred, const Lafan1Window& truth, const std::vector<int>& parents,
                                           const Lafan1Stats& stats, int n_past, int gap, TransitionScore& into) {
  const int J = int(parents.size());
  if (int(pred.root.size()) != gap || int(pred.local.size()) != gap * J) throw Error("lafan1: a transition of the wrong length");
  std::vector<Quatd> Gt(size_t(gap) * J), Gp(size_t(gap) * J);
  std::vector<Vector3d> Pt(size_t(gap) * J), Pp(size_t(gap) * J);
  lafan1_fk(parents, stats.offsets, gap, &truth.root[size_t(n_past)], &truth.local[size_t(n_past) * J], Gt.data(), Pt.data());
  lafan1_fk(parents, stats.offsets, gap, pred.root.data(), pred.local.data(), Gp.data(), Pp.data());
  double l2q = 0, l2p = 0;
  for (int k = 0; k < gap; ++k) {
    double q2 = 0, p2 = 0;
    for (int j = 0; j < J; ++j) {
      const Quatd &a = Gp[size_t(k) * J + j], &b = Gt[size_t(k) * J + j];
      q2 += (a.w - b.w) * (a.w - b.w) + (a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z);
      for (int d = 0; d < 3; ++d) {
        const double m = stats.mean[size_t(3 * j + d)], s = stats.stddev[size_t(3 * j + d)];
        const double e = (Pp[size_t(k) * J + j][d] - m) / s - (Pt[size_t(k) * J + j][d] - m) / s;
        p2 += e * e;
      }
    }
    l2q += std::sqrt(q2), l2p += std::sqrt(p2);
  }
  into.l2q_sum += l2q, into.l2p_sum += l2p, into.frames += size_t(gap), ++into.windows;
  // benchmarks.fast_npss: the real part of each component's DFT over the gap, squared, as a
  // distribution over all gap frequencies; EMD of the CDFs weighted by the truth's power.
  std::vector<double> cosines(size_t(gap) * gap);
  for (int f = 0; f < gap; ++f)
    for (int k = 0; k < gap; ++k) cosines[size_t(f) * gap + k] = std::cos(2 * M_PI * double((long(f) * k) % gap) / double(gap));
  std::vector<double> pg(static_cast<size_t>(gap)), pp(static_cast<size_t>(gap));
  auto component = [](const Quatd& q, int c) { return c == 0 ? q.w : c == 1 ? q.x : c == 2 ? q.y : q.z; };
  for (int j = 0; j < J; ++j)
    for (int c = 0; c < 4; ++c) {
      double tg = 0, tp = 0;
      for (int f = 0; f < gap; ++f) {
        double rg = 0, rp = 0;
        for (int k = 0; k < gap; ++k) {
          rg += component(Gt[size_t(k) * J + j], c) * cosines[size_t(f) * gap + k];
          rp += component(Gp[size_t(k) * J + j], c) * cosines[size_t(f) * gap + k];
        }
        pg[size_t(f)] = rg * rg, pp[size_t(f)] = rp * rp, tg += rg * rg, tp += rp * rp;
      }
      if (tg <= 0) continue;
      double cg = 0, cp = 0, emd = 0;
      for (int f = 0; f < gap; ++f) {
        cg += pg[size_t(f)] / tg, cp += tp > 0 ? pp[size_t(f)] / tp : 0.0;
        emd += std::abs(cp - cg);
      }
      into.npss_weighted += emd * tg, into.npss_weight += tg;
    }
  return {l2q / gap, l2p / gap};
}

}  // namespace nrmf::benchmark
