// library_fill (library_fill.hpp): a brute-force nearest search in the shape's whitened
// components (host/priors/motion_library), ties broken by window order, over a tension-spline base.
#include "host/tto/library_fill.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "kernels/error.hpp"

namespace nrmf::tto {

using Eigen::Vector3d;

namespace {

constexpr int J = 22;

// The gap's base positions given its known frames: x_1 .. x_G minimising the squared second
// differences through x_{-1}, x_0 (the last two context frames) and x_{G+1} (the frame after the
// gap), as the optimiser's smoothness term alone would, plus `tension` times the squared first
// differences, which shortens how far the last known velocity carries (tension -> infinity: LERP).
// Row g: weights of (x_{-1}, x_0, x_{G+1}), summing to one, so the base moves with the window.
Eigen::MatrixXd base_weights(int G, double tension) {
  // Rows 0 .. G: d_s = x_{s-1} - 2 x_s + x_{s+1}; rows G+1 .. 2G+1: sqrt(tension) (x_{s+1} - x_s).
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(2 * G + 2, G), K = Eigen::MatrixXd::Zero(2 * G + 2, 3);
  auto put = [&](int row, int s, double c) {
    if (s == -1)
      K(row, 0) -= c;
    else if (s == 0)
      K(row, 1) -= c;
    else if (s == G + 1)
      K(row, 2) -= c;
    else
      D(row, s - 1) += c;
  };
  const double t = std::sqrt(std::max(tension, 0.0));
  for (int s = 0; s <= G; ++s) put(s, s - 1, 1), put(s, s, -2), put(s, s + 1, 1), put(G + 1 + s, s, -t), put(G + 1 + s, s + 1, t);
  return (D.transpose() * D).ldlt().solve(D.transpose() * K);
}

}  // namespace

LibraryFill library_fill(const MotionLibrary& library, const std::vector<Vector3d>& p, int T, int start, int end,
                         const LibraryFillOptions& o) {
  const int context = o.context, k = o.k;
  const double spread = o.spread, tension = o.tension;
  if (start < 1 || end <= start || end >= T || p.size() != size_t(T) * J)
    throw Error("library_fill: the gap needs known frames on both sides");
  if (k < 1 || !(spread > 0)) throw Error("library_fill: k must be at least 1 and the spread positive");
  const int C = std::max(1, std::min(context, start)), G = end - start, L = C + G + 1, first = start - C;
  const LibraryWindows& lw = library.windows(C, G);
  const int n = int(lw.at.size());
  if (n == 0) return {};
  LibraryFill out;
  // The query's known frames are its frames first .. start - 1 and end: a window starting at
  // `first` whose gap is unknown (library_known_coordinates reads only its known frames).
  std::vector<Vector3d> query(size_t(L) * J, Vector3d::Zero());
  for (int m = 0; m < C; ++m) std::copy_n(&p[size_t(first + m) * J], J, &query[size_t(m) * J]);
  std::copy_n(&p[size_t(end) * J], J, &query[size_t(L - 1) * J]);
  Eigen::VectorXf x(lw.mean.size());
  library_known_coordinates(query.data(), C, L, x.data());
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
  out.nearest = d0 / double(std::max<Eigen::Index>(1, lw.features.rows()));
  if (o.reach > 0) out.blend = std::exp(-out.nearest / o.reach);
  std::vector<double> weight(static_cast<size_t>(kk));
  double total = 0;
  for (int r = 0; r < kk; ++r) total += weight[size_t(r)] = std::exp(-(dist[size_t(order[size_t(r)])] - d0) / (spread * d0 + 1e-12));
  const LibraryFrame qf = library_frame(&p[size_t(start - 1) * J]);
  // The base the residuals are taken over (LERP with a single context frame: no velocity known).
  Eigen::MatrixXd beta = Eigen::MatrixXd::Zero(G, 3);
  if (C >= 2)
    beta = base_weights(G, tension);
  else
    for (int g = 0; g < G; ++g) beta(g, 2) = double(g + 1) / double(G + 1), beta(g, 1) = 1 - beta(g, 2);
  // Known frames x_{-1}, x_0, x_{G+1} of a window that starts at q (context C).
  auto base = [&](const Vector3d* q, int g, int i) {
    const Vector3d before = C >= 2 ? q[size_t(C - 2) * J + i] : q[size_t(C - 1) * J + i];
    return Vector3d(beta(g, 0) * before + beta(g, 1) * q[size_t(C - 1) * J + i] + beta(g, 2) * q[size_t(L - 1) * J + i]);
  };
  std::vector<Vector3d> fill(size_t(G) * J);
  for (int g = 0; g < G; ++g)
    for (int i = 0; i < J; ++i) fill[size_t(g) * J + i] = base(&query[0], g, i);
  std::vector<Vector3d> window(size_t(L) * J);
  for (int r = 0; r < kk; ++r) {
    const auto [clip, first_frame] = lw.at[size_t(order[size_t(r)])];
    library.decode(clip, first_frame, L, window.data());
    const Vector3d* q0 = window.data();
    const LibraryFrame f = library_frame(q0 + size_t(C - 1) * J);
    const double wr = o.reach > 0 ? out.blend * weight[size_t(r)] / total : weight[size_t(r)] / total;
    for (int g = 0; g < G; ++g)
      for (int i = 0; i < J; ++i) fill[size_t(g) * J + i] += wr * (qf.R.transpose() * (f.R * (q0[size_t(C + g) * J + i] - base(q0, g, i))));
  }
  out.positions = std::move(fill);
  return out;
}

}  // namespace nrmf::tto
