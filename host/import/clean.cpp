// Detection of synthetic, dropout and frozen frames (data README "Known data-quality issues").
#include "host/import/clean.hpp"

#include <cmath>

namespace nrmf {

namespace {

bool all_zero(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (v[i] != 0.0) return false;
  return true;
}

bool identical(const double* a, const double* b, int n) {
  for (int i = 0; i < n; ++i)
    if (a[i] != b[i]) return false;
  return true;
}

// A converter-prepended rest pose: every joint below the pelvis within 25 deg of its zero
// rotation, and a jump of more than 5 deg per joint on average to the next real frame. Real
// capture changes by well under a degree per frame at 30 fps and above.
bool synthetic_rest_frame(const bvh::File& f, int pelvis, int next) {
  const int J = int(f.joints.size());
  std::vector<Quatd> r0(J), r1(J);
  std::vector<Eigen::Vector3d> t0(J), t1(J);
  bvh::evaluate(f, 0, r0.data(), t0.data());
  bvh::evaluate(f, next, r1.data(), t1.data());
  double jump = 0;
  int n = 0;
  for (int j = 0; j < J; ++j) {
    if (f.joints[j].end_site || j == pelvis || j == 0) continue;
    bool below = false;
    for (int p = f.joints[j].parent; p >= 0; p = f.joints[p].parent) below |= p == pelvis;
    if (!below) continue;
    if (2 * so3::geodesic_distance(r0[j], Quatd::identity()) > 25 * M_PI / 180) return false;
    jump += 2 * so3::geodesic_distance(r0[j], r1[j]);
    ++n;
  }
  return n > 0 && jump / n > 5 * M_PI / 180;
}

}  // namespace

FrameSelection select_frames(const bvh::File& f, int pelvis) {
  FrameSelection s;
  const int nc = f.channel_count();
  auto row = [&](int t) { return &f.values[size_t(t) * nc]; };
  std::vector<int> candidates;
  for (int t = 0; t < f.frames; ++t) {
    if (all_zero(row(t), nc))
      s.dropout.push_back(t);
    else
      candidates.push_back(t);
  }
  if (candidates.size() >= 2 && candidates[0] == 0 && synthetic_rest_frame(f, pelvis, candidates[1])) {
    s.synthetic.push_back(0);
    candidates.erase(candidates.begin());
  }
  s.keep = candidates;
  for (size_t i = 0; i < s.keep.size();) {
    size_t k = i + 1;
    while (k < s.keep.size() && identical(row(s.keep[k]), row(s.keep[i]), nc)) ++k;
    if (int(k - i) >= kMinFrozenRun) s.frozen.push_back({s.keep[i], s.keep[k - 1]});
    i = k;
  }
  return s;
}

}  // namespace nrmf
