// Training samples and distance targets for the three fields (DESIGN §6/§8; precise
// definitions in docs/field-targets.md): NRDF pose noise, conditional velocity/acceleration
// noise, and targets = exact distance to the nearest data sample among faiss candidates.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "host/dataset/dataset.hpp"
#include "kernels/mlp/field_kind.hpp"

namespace nrmf {

class KnnIndex;

// The data manifold targets refer to: states of the training split.
struct FieldData {
  long n = 0;
  double fps = kInternalFps;
  std::vector<Quatd> theta;                 // n x 21
  std::vector<Eigen::Vector3d> omega;       // n x 21, rad/s
  std::vector<Eigen::Vector3d> acc;         // n x 21, rad/s^2
  double omega_spread = 0, acc_spread = 0;  // mean_j |w_j|/fps and |a_j|/fps^2 over the data

  static FieldData from_states(const StateSet& s, double fps);
};

struct NoiseConfig {
  std::vector<double> pose_sigmas = {0.05, 0.1, 0.2, 0.4, 0.8};    // sigma of the total angle (rad)
  std::vector<double> motion_scales = {0.25, 0.5, 1.0, 2.0, 4.0};  // sigma of the budget, x data spread
  double theta_jitter = 0.05;                                      // conditioning jitter: NRDF noise with this sigma (rad)
  double omega_jitter = 0.1;                                       // acceleration samples: omega jitter, x omega spread
  int candidates = 64;                                             // faiss candidates per query
  int neighbours = 16;                                             // K nearest conditioning states for the conditional fields
  bool fixed_budget = false;                                       // evaluation: the sigma/scale is the exact budget, not |N(0, sigma^2)|
};

struct SampleSet {
  FieldKind kind = FieldKind::Pose;
  long n = 0;
  std::vector<Quatd> theta;            // n x 21
  std::vector<Eigen::Vector3d> omega;  // n x 21 (velocity, acceleration)
  std::vector<Eigen::Vector3d> acc;    // n x 21 (acceleration)
  std::vector<int64_t> source;         // data row the sample was made from
  std::vector<float> scale;            // noise sigma (pose, rad) or budget scale (x spread)
  std::vector<float> target;           // distance target (DESIGN §2 units)
  bool source_in_data = true;          // false when the sources are not rows of the target data
};

SampleSet make_noisy_samples(const FieldData& d, FieldKind kind, long n, const NoiseConfig& cfg, uint64_t seed);

// Per-sample exact distances of DESIGN §2 over the 21 modelled joints.
double pose_distance21(const Quatd* a, const Quatd* b);
double motion_distance21(const Eigen::Vector3d* a, const Eigen::Vector3d* b, double unit);

class TargetFinder {
 public:
  // shard_index: this rank's index holds only its share of the data rows (--shard-index).
  TargetFinder(const FieldData& d, FieldKind kind, const NoiseConfig& cfg, bool shard_index = false);
  ~TargetFinder();
  // Fills s.target[begin, end) by candidate search + exact re-ranking (+ the source sample).
  void compute(SampleSet& s, long begin, long end) const;
  void compute(SampleSet& s) const { compute(s, 0, s.n); }
  // Under mpirun: each rank finds the targets of its share of the samples, and every
  // rank ends up with all of them, equal to what compute(s) gives in one process. With a sharded
  // index every rank searches its rows for all queries and each query's owner merges the
  // candidates by distance.
  void compute_on_ranks(SampleSet& s) const;
  // The same definition by brute force over all data (the audit oracle).
  double exact(const SampleSet& s, long i) const;

 private:
  std::vector<float> key(const SampleSet& s, long i) const;
  // The keys of samples [b0, b0 + nb), one row each.
  void queries_for(const SampleSet& s, long b0, long nb, std::vector<float>& queries) const;
  void compute_sharded(SampleSet& s) const;
  double target_from(const SampleSet& s, long i, const std::vector<int64_t>& cand) const;
  const FieldData& d_;
  FieldKind kind_;
  NoiseConfig cfg_;
  int dim_ = 0;
  bool sharded_ = false;
  long first_row_ = 0;  // the index's row 0 is data row first_row_
  std::unique_ptr<KnnIndex> index_;
};

}  // namespace nrmf
