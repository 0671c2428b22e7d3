// library_fill (motion_library.hpp): the windows of a shape whitened once per library, then a
// brute-force nearest search in the components, ties broken by window order.
#include "host/tto/motion_library.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "kernels/error.hpp"
#include "kernels/projection/window_prior.hpp"

namespace nrmf::tto {

using Eigen::Vector3d;

namespace {

constexpr int J = 22;

// A window's canonical frame, from its frame `frame`: x -> R (x - centre).
struct Canonical {
  Vector3d centre;
  Eigen::Matrix3d R;
};

Canonical canonical_of(const Vector3d* frame) { return {frame[0], heading_turn(frame[1] - frame[2])}; }

// The known frames (0 .. C-1 and L-1) of the window starting at q, in its canonical frame.
void known_coordinates(const Vector3d* q, int C, int L, float* out) {
  const Canonical f = canonical_of(q + size_t(C - 1) * J);
  size_t k = 0;
  for (int m = 0; m <= C; ++m) {
    const Vector3d* frame = q + size_t(m < C ? m : L - 1) * J;
    for (int i = 0; i < J; ++i) {
      const Vector3d v = f.R * (frame[i] - f.centre);
      for (int a = 0; a < 3; ++a) out[k++] = float(v[a]);
    }
  }
}

}  // namespace

const LibraryWindows& MotionLibrary::windows(int C, int G) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::unique_ptr<LibraryWindows>& slot = shapes_[{C, G}];
  if (slot) return *slot;
  slot = std::make_unique<LibraryWindows>();
  LibraryWindows& w = *slot;
  const int L = C + G + 1, D = (C + 1) * J * 3, step = std::max(1, stride);
  for (size_t c = 0; c < clips.size(); ++c)
    for (int s = 0; s + L <= int(clips[c].size() / J); s += step) w.at.emplace_back(int(c), s);
  const int n = int(w.at.size());
  if (n == 0) return w;
  auto window = [&](int i) { return &clips[size_t(w.at[size_t(i)].first)][size_t(w.at[size_t(i)].second) * J]; };
  // Principal components of every fourth window (all of them when there are few).
  const int every = n >= 4 * D ? 4 : 1, m = (n + every - 1) / every;
  Eigen::MatrixXf S(D, m);
#pragma omp parallel for schedule(static)
  for (int j = 0; j < m; ++j) known_coordinates(window(j * every), C, L, S.col(j).data());
  w.mean = S.rowwise().mean();
  S.colwise() -= w.mean;
  const Eigen::MatrixXd cov = (S * S.transpose()).cast<double>() / double(m);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const int d = std::min(kLibraryComponents, D);
  const double floor = 1e-9 * std::max(eig.eigenvalues().maxCoeff(), 1e-30);
  w.whiten.resize(d, D);
  for (int r = 0; r < d; ++r) {
    const int e = D - 1 - r;  // eigenvalues ascend
    w.whiten.row(r) = (eig.eigenvectors().col(e) / std::sqrt(std::max(eig.eigenvalues()[e], floor))).transpose().cast<float>();
  }
  w.features.resize(d, n);
#pragma omp parallel
  {
    Eigen::VectorXf x(D);
#pragma omp for schedule(static)
    for (int i = 0; i < n; ++i) {
      known_coordinates(window(i), C, L, x.data());
      w.features.col(i).noalias() = w.whiten * (x - w.mean);
    }
  }
  return w;
}

std::vector<Vector3d> library_fill(const MotionLibrary& library, const std::vector<Vector3d>& p, int T, int start, int end, int context,
                                   int k, double spread) {
  if (start < 1 || end <= start || end >= T || p.size() != size_t(T) * J) throw Error("library_fill: the gap needs known frames on both sides");
  if (k < 1 || !(spread > 0)) throw Error("library_fill: k must be at least 1 and the spread positive");
  const int C = std::max(1, std::min(context, start)), G = end - start, L = C + G + 1, first = start - C;
  const LibraryWindows& lw = library.windows(C, G);
  const int n = int(lw.at.size());
  if (n == 0) return {};
  // The query's known frames are its frames first .. start - 1 and end: a window starting at
  // `first` whose gap is unknown (known_coordinates reads only its known frames).
  std::vector<Vector3d> query(size_t(L) * J, Vector3d::Zero());
  for (int m = 0; m < C; ++m) std::copy_n(&p[size_t(first + m) * J], J, &query[size_t(m) * J]);
  std::copy_n(&p[size_t(end) * J], J, &query[size_t(L - 1) * J]);
  Eigen::VectorXf x(lw.mean.size());
  known_coordinates(query.data(), C, L, x.data());
  const Eigen::VectorXf q = lw.whiten * (x - lw.mean);
  std::vector<float> dist(static_cast<size_t>(n));
#pragma omp parallel for schedule(static)
  for (int i = 0; i < n; ++i) dist[size_t(i)] = (lw.features.col(i) - q).squaredNorm();
  std::vector<int> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  const int kk = std::min(k, n);
  std::partial_sort(order.begin(), order.begin() + kk, order.end(),
                    [&](int a, int b) { return dist[size_t(a)] < dist[size_t(b)] || (dist[size_t(a)] == dist[size_t(b)] && a < b); });
  // Kernel weights relative to the nearest: a near match dominates, far ones average.
  const double d0 = dist[size_t(order[0])];
  std::vector<double> weight(static_cast<size_t>(kk));
  double total = 0;
  for (int r = 0; r < kk; ++r) total += weight[size_t(r)] = std::exp(-(dist[size_t(order[size_t(r)])] - d0) / (spread * d0 + 1e-12));
  const Canonical qf = canonical_of(&p[size_t(start - 1) * J]);
  std::vector<Vector3d> fill(size_t(G) * J);
  for (int g = 0; g < G; ++g) {
    const double u = double(g + 1) / double(G + 1);
    for (int i = 0; i < J; ++i) fill[size_t(g) * J + i] = (1 - u) * p[size_t(start - 1) * J + i] + u * p[size_t(end) * J + i];
  }
  for (int r = 0; r < kk; ++r) {
    const Vector3d* q0 = &library.clips[size_t(lw.at[size_t(order[size_t(r)])].first)][size_t(lw.at[size_t(order[size_t(r)])].second) * J];
    const Canonical f = canonical_of(q0 + size_t(C - 1) * J);
    const double wr = weight[size_t(r)] / total;
    for (int g = 0; g < G; ++g) {
      const double u = double(g + 1) / double(G + 1);
      for (int i = 0; i < J; ++i) {
        const Vector3d a = f.R * (q0[size_t(C - 1) * J + i] - f.centre), b = f.R * (q0[size_t(L - 1) * J + i] - f.centre);
        const Vector3d residual = f.R * (q0[size_t(C + g) * J + i] - f.centre) - ((1 - u) * a + u * b);
        fill[size_t(g) * J + i] += wr * (qf.R.transpose() * residual);
      }
    }
  }
  return fill;
}

}  // namespace nrmf::tto
