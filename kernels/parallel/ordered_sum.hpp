// The data-parallel gradient sum (docs/scale.md): the leaves of a global batch are summed
// by one fixed binary tree over leaf indices, whichever rank computed which leaf, so N ranks give
// bit for bit the weights one process gives. The exchange is a reduce-scatter plus an allgather.
#pragma once

#include <functional>
#include <vector>

namespace nrmf::parallel {

// Rank r owns the contiguous leaves [leaf_begin(L, N, r), leaf_begin(L, N, r + 1)).
int leaf_begin(int leaves, int ranks, int rank);

// A node of the fixed tree: the leaves [lo, hi); inner nodes split at (lo + hi) / 2.
struct TreeNode {
  int lo = 0, hi = 0, owner = 0;
};

// The largest subtrees one rank owns whole, in depth-first order: what each rank sums locally.
std::vector<TreeNode> owned_subtrees(int leaves, int ranks);

// out (n) = the tree sum over the leaves, given the owned subtrees' sums in owned_subtrees order.
void combine_subtrees(int leaves, int ranks, const std::vector<const float*>& subtree_sums, long n, float* out);

// The sum of leaves [lo, hi) by the fixed tree; leaf(i, buffer) writes leaf i's n values.
void tree_sum(int lo, int hi, long n, const std::function<void(int, float*)>& leaf, float* out);

// Every rank calls it with the same leaves and n; leaf(i, buffer) is called for this rank's leaves
// only. out (n) ends up the same on every rank and equal to tree_sum(0, leaves, ...) in one process.
void ordered_allreduce(int leaves, long n, const std::function<void(int, float*)>& leaf, float* out);

// Every rank's values concatenated in rank order, on every rank (MPI_Allgatherv).
std::vector<float> allgather_concat(const std::vector<float>& mine);
std::vector<double> allgather_concat(const std::vector<double>& mine);

}  // namespace nrmf::parallel
