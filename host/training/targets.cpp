// Noise models and nearest-data targets (docs/field-targets.md).
#include "host/training/targets.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "host/training/knn.hpp"
#include "kernels/error.hpp"
#include "kernels/parallel/cluster.hpp"
#include "kernels/parallel/ordered_sum.hpp"
#include "kernels/parallel/thread_budget.hpp"

namespace nrmf {

using Eigen::Vector3d;
constexpr int J = kModelledJoints;

FieldData FieldData::from_states(const StateSet& s, double fps) {
  FieldData d;
  d.n = s.rows;
  d.fps = fps;
  d.theta.resize(size_t(d.n) * J);
  d.omega.resize(size_t(d.n) * J);
  d.acc.resize(size_t(d.n) * J);
  double ws = 0, as = 0;
  for (size_t i = 0; i < d.theta.size(); ++i) {
    d.theta[i] = so3::canonical_hemisphere(Quatd{s.theta[4 * i], s.theta[4 * i + 1], s.theta[4 * i + 2], s.theta[4 * i + 3]});
    d.omega[i] = Vector3d(s.omega[3 * i], s.omega[3 * i + 1], s.omega[3 * i + 2]);
    d.acc[i] = Vector3d(s.acc[3 * i], s.acc[3 * i + 1], s.acc[3 * i + 2]);
    ws += d.omega[i].norm() / fps;
    as += d.acc[i].norm() / (fps * fps);
  }
  if (d.n > 0) {
    d.omega_spread = ws / double(d.theta.size());
    d.acc_spread = as / double(d.theta.size());
  }
  return d;
}

double pose_distance21(const Quatd* a, const Quatd* b) {
  double s = 0;
  for (int j = 0; j < J; ++j) s += std::acos(std::min(1.0, std::abs(a[j].dot(b[j]))));
  return s / J;
}

double motion_distance21(const Vector3d* a, const Vector3d* b, double unit) {
  double s = 0;
  for (int j = 0; j < J; ++j) s += (a[j] - b[j]).norm();
  return s / (J * unit);
}

namespace {

Vector3d random_direction(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  Vector3d v;
  do v = Vector3d(n(rng), n(rng), n(rng));
  while (v.norm() < 1e-9);
  return v.normalized();
}

// A total budget |N(0, sigma^2)| split over the joints with random weights (NRDF): the mean of the
// per-joint magnitudes equals the budget.
std::vector<double> split_budget(double sigma, bool fixed, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, sigma);
  std::uniform_real_distribution<double> u(0, 1);
  const double budget = fixed ? sigma : std::abs(n(rng));
  std::vector<double> w(J);
  double sum = 0;
  for (auto& x : w) sum += (x = u(rng));
  for (auto& x : w) x = budget * J * x / std::max(sum, 1e-12);
  return w;
}

void perturb_pose(Quatd* q, double sigma, bool fixed, std::mt19937_64& rng) {
  const auto angles = split_budget(sigma, fixed, rng);
  for (int j = 0; j < J; ++j) q[j] = so3::canonical_hemisphere(so3::plus(q[j], Vector3d(random_direction(rng) * angles[j])));
}

void perturb_vectors(Vector3d* v, double sigma, double unit, bool fixed, std::mt19937_64& rng) {
  const auto mags = split_budget(sigma, fixed, rng);
  for (int j = 0; j < J; ++j) v[j] += random_direction(rng) * (mags[j] * unit);
}

}  // namespace

SampleSet make_noisy_samples(const FieldData& d, FieldKind kind, long n, const NoiseConfig& cfg, uint64_t seed) {
  if (d.n == 0) throw Error("no training states to make samples from");
  SampleSet s;
  s.kind = kind;
  s.n = n;
  s.theta.resize(size_t(n) * J);
  if (kind != FieldKind::Pose) s.omega.resize(size_t(n) * J);
  if (kind == FieldKind::Acceleration) s.acc.resize(size_t(n) * J);
  s.source.resize(n);
  s.scale.resize(n);
  s.target.assign(n, 0.0f);
  const double fps = d.fps;
#pragma omp parallel for schedule(static)
  for (long i = 0; i < n; ++i) {
    // One generator per sample: the set does not depend on the thread count.
    std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + uint64_t(i));
    std::uniform_int_distribution<long> pick(0, d.n - 1);
    const long src = pick(rng);
    s.source[i] = src;
    Quatd* q = &s.theta[size_t(i) * J];
    std::copy_n(&d.theta[size_t(src) * J], J, q);
    const auto& scales = kind == FieldKind::Pose ? cfg.pose_sigmas : cfg.motion_scales;
    const double sc = scales[std::uniform_int_distribution<size_t>(0, scales.size() - 1)(rng)];
    s.scale[i] = float(sc);
    if (kind == FieldKind::Pose) {
      perturb_pose(q, sc, cfg.fixed_budget, rng);
      continue;
    }
    perturb_pose(q, cfg.theta_jitter, false, rng);
    Vector3d* w = &s.omega[size_t(i) * J];
    std::copy_n(&d.omega[size_t(src) * J], J, w);
    if (kind == FieldKind::Velocity) {
      perturb_vectors(w, sc * d.omega_spread, fps, cfg.fixed_budget, rng);
    } else {
      perturb_vectors(w, cfg.omega_jitter * d.omega_spread, fps, false, rng);
      Vector3d* a = &s.acc[size_t(i) * J];
      std::copy_n(&d.acc[size_t(src) * J], J, a);
      perturb_vectors(a, sc * d.acc_spread, fps * fps, cfg.fixed_budget, rng);
    }
  }
  return s;
}

TargetFinder::TargetFinder(const FieldData& d, FieldKind kind, const NoiseConfig& cfg, bool shard_index) : d_(d), kind_(kind), cfg_(cfg) {
  dim_ = kind == FieldKind::Acceleration ? J * 7 : J * 4;
  const int N = parallel::cluster_size(), me = parallel::cluster_rank();
  sharded_ = shard_index && N > 1;
  first_row_ = sharded_ ? d.n * me / N : 0;
  const long rows = sharded_ ? d.n * (me + 1) / N - first_row_ : d.n;
  std::vector<float> keys(size_t(rows) * dim_);
  for (long r = 0; r < rows; ++r) {
    const long i = first_row_ + r;
    for (int j = 0; j < J; ++j) {
      float* k = &keys[size_t(r) * dim_ + j * 4];
      const Quatd& q = d.theta[size_t(i) * J + j];
      k[0] = float(q.w), k[1] = float(q.x), k[2] = float(q.y), k[3] = float(q.z);
      if (kind == FieldKind::Acceleration)
        for (int a = 0; a < 3; ++a) keys[size_t(r) * dim_ + J * 4 + j * 3 + a] = float(d.omega[size_t(i) * J + j][a] / d.fps);
    }
  }
  index_ = std::make_unique<KnnIndex>(dim_, keys.data(), rows);
}

TargetFinder::~TargetFinder() = default;

std::vector<float> TargetFinder::key(const SampleSet& s, long i) const {
  std::vector<float> k(dim_);
  for (int j = 0; j < J; ++j) {
    const Quatd q = so3::canonical_hemisphere(s.theta[size_t(i) * J + j]);
    k[j * 4] = float(q.w), k[j * 4 + 1] = float(q.x), k[j * 4 + 2] = float(q.y), k[j * 4 + 3] = float(q.z);
    if (kind_ == FieldKind::Acceleration)
      for (int a = 0; a < 3; ++a) k[J * 4 + j * 3 + a] = float(s.omega[size_t(i) * J + j][a] / d_.fps);
  }
  return k;
}

// The definition (docs/field-targets.md): pose: min d_R over the candidates and the source.
// Velocity: the K candidates nearest by d_R (plus the source) are the conditioning neighbours,
// the target is their min d_w. Acceleration: neighbours by d_R + d_w, target min d_a.
double TargetFinder::target_from(const SampleSet& s, long i, const std::vector<int64_t>& cand_in) const {
  std::vector<int64_t> cand = cand_in;
  cand.erase(std::remove(cand.begin(), cand.end(), int64_t(-1)), cand.end());
  const Quatd* q = &s.theta[size_t(i) * J];
  const double fps = d_.fps;
  const bool with_source = s.source_in_data;
  if (kind_ == FieldKind::Pose) {
    double best = with_source ? pose_distance21(q, &d_.theta[size_t(s.source[i]) * J]) : 1e300;
    for (int64_t c : cand) best = std::min(best, pose_distance21(q, &d_.theta[size_t(c) * J]));
    return best;
  }
  std::vector<std::pair<double, int64_t>> ranked;
  ranked.reserve(cand.size());
  for (int64_t c : cand) {
    if (with_source && c == s.source[i]) continue;
    double r = pose_distance21(q, &d_.theta[size_t(c) * J]);
    if (kind_ == FieldKind::Acceleration) r += motion_distance21(&s.omega[size_t(i) * J], &d_.omega[size_t(c) * J], fps);
    ranked.emplace_back(r, c);
  }
  const size_t K = std::min(ranked.size(), size_t(cfg_.neighbours));
  std::partial_sort(ranked.begin(), ranked.begin() + long(K), ranked.end());
  ranked.resize(K);
  if (with_source) ranked.emplace_back(0.0, s.source[i]);
  double best = 1e300;
  for (const auto& [r, c] : ranked) {
    const double t = kind_ == FieldKind::Velocity ? motion_distance21(&s.omega[size_t(i) * J], &d_.omega[size_t(c) * J], fps)
                                                  : motion_distance21(&s.acc[size_t(i) * J], &d_.acc[size_t(c) * J], fps * fps);
    best = std::min(best, t);
  }
  return best;
}

namespace {
constexpr long kQueryBlock = 8192;
}

void TargetFinder::queries_for(const SampleSet& s, long b0, long nb, std::vector<float>& queries) const {
  queries.resize(size_t(nb) * dim_);
  for (long i = 0; i < nb; ++i) {
    const auto kq = key(s, b0 + i);
    std::copy(kq.begin(), kq.end(), &queries[size_t(i) * dim_]);
  }
}

void TargetFinder::compute(SampleSet& s, long begin, long end) const {
  if (sharded_) throw Error("a sharded target index answers only through compute_on_ranks");
  const int k = cfg_.candidates;
  std::vector<int64_t> labels;
  std::vector<float> queries;
  for (long b0 = begin; b0 < end; b0 += kQueryBlock) {
    parallel::adapt_threads();
    const long nb = std::min(kQueryBlock, end - b0);
    queries_for(s, b0, nb, queries);
    labels.resize(size_t(nb) * k);
    index_->search(queries.data(), nb, k, labels.data());
#pragma omp parallel for schedule(static)
    for (long i = 0; i < nb; ++i) {
      const std::vector<int64_t> cand(&labels[size_t(i) * k], &labels[size_t(i) * k] + k);
      s.target[b0 + i] = float(target_from(s, b0 + i, cand));
    }
  }
}

void TargetFinder::compute_on_ranks(SampleSet& s) const {
  const int N = parallel::cluster_size(), me = parallel::cluster_rank();
  if (sharded_) return compute_sharded(s);
  if (N == 1) return compute(s);
  const long lo = s.n * me / N, hi = s.n * (me + 1) / N;
  compute(s, lo, hi);
  const std::vector<float> all = parallel::allgather_concat(std::vector<float>(s.target.begin() + lo, s.target.begin() + hi));
  std::copy(all.begin(), all.end(), s.target.begin());
}

// Per block of queries: every rank searches its shard for all of them, the candidates of query
// slice r go to rank r, which keeps the k nearest over all shards (ties by row, as one index
// would) and re-ranks them exactly; the targets are then shared.
void TargetFinder::compute_sharded(SampleSet& s) const {
  const int N = parallel::cluster_size(), me = parallel::cluster_rank();
  const int k = cfg_.candidates;
  std::vector<int64_t> labels;
  std::vector<float> queries, dist;
  for (long b0 = 0; b0 < s.n; b0 += kQueryBlock) {
    parallel::adapt_threads();
    const long nb = std::min(kQueryBlock, s.n - b0);
    queries_for(s, b0, nb, queries);
    labels.resize(size_t(nb) * k);
    dist.resize(size_t(nb) * k);
    index_->search(queries.data(), nb, k, labels.data(), dist.data());
    std::vector<long> rows(labels.size()), counts(static_cast<size_t>(N)), got;
    for (size_t i = 0; i < labels.size(); ++i) rows[i] = labels[i] < 0 ? -1 : long(labels[i] + first_row_);
    for (int r = 0; r < N; ++r) counts[size_t(r)] = (nb * (r + 1) / N - nb * r / N) * k;
    const std::vector<float> d_in = parallel::exchange(dist, counts, &got);
    const std::vector<long> r_in = parallel::exchange(rows, counts, &got);
    const long q0 = nb * me / N, nq = nb * (me + 1) / N - q0;
    std::vector<float> mine(static_cast<size_t>(nq));
#pragma omp parallel for schedule(static)
    for (long q = 0; q < nq; ++q) {
      std::vector<std::pair<float, long>> all;
      long at = 0;
      for (int r = 0; r < N; ++r) {
        for (int c = 0; c < k; ++c) {
          const size_t p = size_t(at + q * k + c);
          if (r_in[p] >= 0) all.emplace_back(d_in[p], r_in[p]);
        }
        at += got[size_t(r)];
      }
      const size_t keep = std::min(all.size(), size_t(k));
      std::partial_sort(all.begin(), all.begin() + long(keep), all.end());
      std::vector<int64_t> cand;
      for (size_t c = 0; c < keep; ++c) cand.push_back(all[c].second);
      mine[size_t(q)] = float(target_from(s, b0 + q0 + q, cand));
    }
    const std::vector<float> block = parallel::allgather_concat(mine);
    std::copy(block.begin(), block.end(), s.target.begin() + b0);
  }
}

double TargetFinder::exact(const SampleSet& s, long i) const {
  std::vector<int64_t> all(d_.n);
  for (long c = 0; c < d_.n; ++c) all[c] = c;
  return target_from(s, i, all);
}

}  // namespace nrmf
