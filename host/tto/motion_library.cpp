// library_fill (motion_library.hpp): a brute-force nearest-window search, the clips split between
// the threads and the neighbours ordered by (distance, clip, start) so ties never depend on them.
#include "host/tto/motion_library.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "kernels/error.hpp"

namespace nrmf::tto {

using Eigen::Vector3d;

namespace {

constexpr int J = 22;

// The canonical frame of frame c of a window: x -> R (x - centre).
struct Canonical {
  Vector3d centre;
  Eigen::Matrix3d R;
};

Canonical canonical_of(const Vector3d* frame) {
  const Vector3d hips = frame[1] - frame[2];
  const double a = std::atan2(hips.z(), hips.x()), c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d R;
  R << c, 0, s, 0, 1, 0, -s, 0, c;
  return {frame[0], R};
}

// Squared distance between the known frames of a candidate starting at q and the query's (already
// canonical); stops early once above `bound`.
double known_distance(const Vector3d* q, const Canonical& f, const std::vector<Vector3d>& known, const std::vector<int>& offsets,
                      double bound) {
  double d = 0;
  for (size_t m = 0; m < offsets.size(); ++m) {
    const Vector3d* frame = q + size_t(offsets[m]) * J;
    for (int i = 0; i < J; ++i) d += (f.R * (frame[i] - f.centre) - known[m * J + size_t(i)]).squaredNorm();
    if (d > bound) return d;
  }
  return d;
}

}  // namespace

std::vector<Vector3d> library_fill(const MotionLibrary& library, const std::vector<Vector3d>& p, int T, int start, int end, int context,
                                   int k) {
  if (start < 1 || end <= start || end >= T || p.size() != size_t(T) * J) throw Error("library_fill: the gap needs known frames on both sides");
  if (k < 1) throw Error("library_fill: k must be at least 1");
  const int C = std::max(1, std::min(context, start)), G = end - start, L = C + G + 1;
  // The query's known frames (C before the gap and the one after it) in its canonical frame.
  std::vector<int> offsets;
  for (int m = 0; m < C; ++m) offsets.push_back(m);
  offsets.push_back(L - 1);
  const int first = start - C;
  const Canonical qf = canonical_of(&p[size_t(start - 1) * J]);
  std::vector<Vector3d> known;
  for (int off : offsets)
    for (int i = 0; i < J; ++i) known.push_back(qf.R * (p[size_t(first + off) * J + i] - qf.centre));
  // Each thread keeps its own k best as (distance, clip, start); merged and cut to k after.
  using Hit = std::tuple<double, int, int>;
  std::vector<Hit> hits;
  const int clips = int(library.clips.size()), stride = std::max(1, library.stride);
#pragma omp parallel
  {
    std::vector<Hit> best;
    auto worst = [&] { return best.size() < size_t(k) ? INFINITY : std::get<0>(best.front()); };
#pragma omp for schedule(dynamic)
    for (int c = 0; c < clips; ++c) {
      const std::vector<Vector3d>& clip = library.clips[size_t(c)];
      const int n = int(clip.size() / J);
      for (int s = 0; s + L <= n; s += stride) {
        const Vector3d* q = &clip[size_t(s) * J];
        const double d = known_distance(q, canonical_of(q + size_t(C - 1) * J), known, offsets, worst());
        if (best.size() == size_t(k) && !(Hit{d, c, s} < best.front())) continue;
        if (best.size() == size_t(k)) {
          std::pop_heap(best.begin(), best.end());
          best.pop_back();
        }
        best.emplace_back(d, c, s);
        std::push_heap(best.begin(), best.end());
      }
    }
#pragma omp critical
    hits.insert(hits.end(), best.begin(), best.end());
  }
  if (hits.empty()) return {};
  std::sort(hits.begin(), hits.end());
  hits.resize(std::min(hits.size(), size_t(k)));
  // LERP of the joints plus the neighbours' mean residual over their own LERP, back in the
  // query's frame.
  std::vector<Vector3d> residual(size_t(G) * J, Vector3d::Zero());
  for (const auto& [d, c, s] : hits) {
    const Vector3d* q = &library.clips[size_t(c)][size_t(s) * J];
    const Canonical f = canonical_of(q + size_t(C - 1) * J);
    for (int g = 0; g < G; ++g) {
      const double u = double(g + 1) / double(G + 1);
      for (int i = 0; i < J; ++i) {
        const Vector3d a = f.R * (q[size_t(C - 1) * J + i] - f.centre), b = f.R * (q[size_t(L - 1) * J + i] - f.centre);
        residual[size_t(g) * J + i] += (f.R * (q[size_t(C + g) * J + i] - f.centre) - ((1 - u) * a + u * b)) / double(hits.size());
      }
    }
  }
  std::vector<Vector3d> fill(size_t(G) * J);
  for (int g = 0; g < G; ++g) {
    const double u = double(g + 1) / double(G + 1);
    for (int i = 0; i < J; ++i) {
      const Vector3d lerp = (1 - u) * p[size_t(start - 1) * J + i] + u * p[size_t(end) * J + i];
      fill[size_t(g) * J + i] = lerp + qf.R.transpose() * residual[size_t(g) * J + i];
    }
  }
  return fill;
}

}  // namespace nrmf::tto
