// The fixed-tree gradient sum over ranks (ordered_sum.hpp): each rank sums the subtrees it owns,
// rank s then combines segment s of every subtree by the same tree (MPI_Alltoallv), and the
// segments are shared (MPI_Allgatherv): 2 (N - 1) / N of the vector in and out per rank.
#include "kernels/parallel/ordered_sum.hpp"

#include <algorithm>
#include <cstring>

#include "kernels/parallel/cluster.hpp"

#ifdef NRMF_HAVE_MPI
#include <mpi.h>
#endif

namespace nrmf::parallel {

int leaf_begin(int leaves, int ranks, int rank) { return int(long(leaves) * rank / ranks); }

namespace {

int owner_of(int leaf, int leaves, int ranks) {
  int r = int(long(leaf) * ranks / std::max(1, leaves));
  while (r > 0 && leaf_begin(leaves, ranks, r) > leaf) --r;
  while (r + 1 < ranks && leaf_begin(leaves, ranks, r + 1) <= leaf) ++r;
  return r;
}

// The node [lo, hi) lies within one rank's leaves (a leaf always does).
bool owned_whole(int lo, int hi, int leaves, int ranks) {
  return hi - lo == 1 || owner_of(lo, leaves, ranks) == owner_of(hi - 1, leaves, ranks);
}

void collect(int lo, int hi, int leaves, int ranks, std::vector<TreeNode>& out) {
  if (owned_whole(lo, hi, leaves, ranks)) {
    out.push_back({lo, hi, owner_of(lo, leaves, ranks)});
    return;
  }
  const int mid = (lo + hi) / 2;
  collect(lo, mid, leaves, ranks, out);
  collect(mid, hi, leaves, ranks, out);
}

// Scratch for the right halves, one buffer per tree depth, kept between steps: fresh multi-MB
// buffers each step would cost page faults that rival the gradient itself.
std::vector<float>& scratch(int depth, long n) {
  thread_local std::vector<std::vector<float>> pool;
  if (int(pool.size()) <= depth) pool.resize(size_t(depth) + 1);
  if (long(pool[size_t(depth)].size()) < n) pool[size_t(depth)].resize(size_t(n));
  return pool[size_t(depth)];
}

void add_into(float* out, const float* b, long n) {
  for (long k = 0; k < n; ++k) out[k] = out[k] + b[k];
}

// The fixed tree over [lo, hi): a node for which is_unit holds is written by unit(lo, hi, out),
// any other is split at (lo + hi) / 2 and its halves added, left + right. tree_sum and
// combine_subtrees differ only in their units (leaves, owned subtrees), so they add alike.
void reduce_at(int lo, int hi, long n, const std::function<bool(int, int)>& is_unit, const std::function<void(int, int, float*)>& unit,
               float* out, int depth) {
  if (is_unit(lo, hi)) {
    unit(lo, hi, out);
    return;
  }
  const int mid = (lo + hi) / 2;
  reduce_at(lo, mid, n, is_unit, unit, out, depth + 1);
  float* right = scratch(depth, n).data();
  reduce_at(mid, hi, n, is_unit, unit, right, depth + 1);
  add_into(out, right, n);
}

}  // namespace

std::vector<TreeNode> owned_subtrees(int leaves, int ranks) {
  std::vector<TreeNode> out;
  if (leaves > 0) collect(0, leaves, leaves, ranks, out);
  return out;
}

void combine_subtrees(int leaves, int ranks, const std::vector<const float*>& subtree_sums, long n, float* out) {
  if (leaves <= 0) {
    std::fill(out, out + n, 0.0f);
    return;
  }
  size_t next = 0;
  reduce_at(
      0, leaves, n, [&](int lo, int hi) { return owned_whole(lo, hi, leaves, ranks); },
      [&](int, int, float* o) { std::memcpy(o, subtree_sums[next++], sizeof(float) * size_t(n)); }, out, 0);
}

void tree_sum(int lo, int hi, long n, const std::function<void(int, float*)>& leaf, float* out) {
  if (hi <= lo) {
    std::fill(out, out + n, 0.0f);
    return;
  }
  reduce_at(
      lo, hi, n, [](int a, int b) { return b - a == 1; }, [&](int a, int, float* o) { leaf(a, o); }, out, 0);
}

#ifdef NRMF_HAVE_MPI

void ordered_allreduce(int leaves, long n, const std::function<void(int, float*)>& leaf, float* out) {
  const int N = cluster_size(), me = cluster_rank();
  if (N == 1) {
    tree_sum(0, leaves, n, leaf, out);
    return;
  }
  const std::vector<TreeNode> nodes = owned_subtrees(leaves, N);
  auto seg_begin = [&](int s) { return long(n * s / N); };
  auto seg_len = [&](int s) { return seg_begin(s + 1) - seg_begin(s); };
  std::vector<int> nodes_of(static_cast<size_t>(N), 0);
  for (const TreeNode& t : nodes) ++nodes_of[size_t(t.owner)];
  const int mine = nodes_of[size_t(me)];
  // My subtrees' sums, then laid out by destination segment.
  thread_local std::vector<float> sums, send, recv, seg;
  sums.resize(size_t(mine) * size_t(n));
  int k = 0;
  for (const TreeNode& t : nodes)
    if (t.owner == me) tree_sum(t.lo, t.hi, n, leaf, &sums[size_t(k++) * size_t(n)]);
  send.resize(sums.size());
  std::vector<int> scount(static_cast<size_t>(N)), sdispl(static_cast<size_t>(N)), rcount(static_cast<size_t>(N)),
      rdispl(static_cast<size_t>(N));
  size_t at = 0;
  for (int s = 0; s < N; ++s) {
    sdispl[size_t(s)] = int(at);
    for (int j = 0; j < mine; ++j) {
      std::memcpy(&send[at], &sums[size_t(j) * size_t(n) + size_t(seg_begin(s))], sizeof(float) * size_t(seg_len(s)));
      at += size_t(seg_len(s));
    }
    scount[size_t(s)] = int(at) - sdispl[size_t(s)];
  }
  int total = 0;
  for (int r = 0; r < N; ++r) {
    rdispl[size_t(r)] = total;
    rcount[size_t(r)] = nodes_of[size_t(r)] * int(seg_len(me));
    total += rcount[size_t(r)];
  }
  recv.resize(size_t(total));
  MPI_Alltoallv(send.data(), scount.data(), sdispl.data(), MPI_FLOAT, recv.data(), rcount.data(), rdispl.data(), MPI_FLOAT, MPI_COMM_WORLD);
  // Segment `me` of every subtree, in depth-first order, then the top of the tree over them.
  std::vector<const float*> ptrs;
  std::vector<int> used(static_cast<size_t>(N), 0);
  for (const TreeNode& t : nodes)
    ptrs.push_back(&recv[size_t(rdispl[size_t(t.owner)]) + size_t(used[size_t(t.owner)]++) * size_t(seg_len(me))]);
  seg.resize(size_t(seg_len(me)));
  combine_subtrees(leaves, N, ptrs, seg_len(me), seg.data());
  std::vector<int> counts(static_cast<size_t>(N)), displ(static_cast<size_t>(N));
  for (int s = 0; s < N; ++s) counts[size_t(s)] = int(seg_len(s)), displ[size_t(s)] = int(seg_begin(s));
  MPI_Allgatherv(seg.data(), int(seg.size()), MPI_FLOAT, out, counts.data(), displ.data(), MPI_FLOAT, MPI_COMM_WORLD);
}

namespace {
template <class T>
std::vector<T> allgather_typed(const std::vector<T>& mine, MPI_Datatype type) {
  const int N = cluster_size();
  if (N == 1) return mine;
  int len = int(mine.size());
  std::vector<int> lens(static_cast<size_t>(N)), displ(static_cast<size_t>(N));
  MPI_Allgather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, MPI_COMM_WORLD);
  int total = 0;
  for (int r = 0; r < N; ++r) displ[size_t(r)] = total, total += lens[size_t(r)];
  std::vector<T> all(static_cast<size_t>(total));
  MPI_Allgatherv(mine.data(), len, type, all.data(), lens.data(), displ.data(), type, MPI_COMM_WORLD);
  return all;
}
}  // namespace

std::vector<float> allgather_concat(const std::vector<float>& mine) { return allgather_typed(mine, MPI_FLOAT); }
std::vector<double> allgather_concat(const std::vector<double>& mine) { return allgather_typed(mine, MPI_DOUBLE); }

#else

void ordered_allreduce(int leaves, long n, const std::function<void(int, float*)>& leaf, float* out) { tree_sum(0, leaves, n, leaf, out); }
std::vector<float> allgather_concat(const std::vector<float>& mine) { return mine; }
std::vector<double> allgather_concat(const std::vector<double>& mine) { return mine; }

#endif

}  // namespace nrmf::parallel
