// The adaptive thread count (kernels/parallel/thread_budget): /proc/stat parsing on a known text,
// the rule from busy cores to threads, and a live check with a busy child process beside it; the
// fixed-tree sum that makes data-parallel training independent of the rank count (ordered_sum).
#include <gtest/gtest.h>
#include <omp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <random>
#include <thread>

#include "kernels/parallel/ordered_sum.hpp"
#include "kernels/parallel/thread_budget.hpp"

namespace nrmf::parallel {
namespace {

const char* kStat =
    "cpu  900 10 300 5000 40 0 7 99 0 0\n"
    "cpu0 100 0 50 1000 10 0 2 50 0 0\n"
    "cpu1 200 10 100 2000 20 0 3 49 0 0\n"
    "cpu2 600 0 150 2000 10 0 2 0 0 0\n"
    "intr 12345 0 0\n"
    "ctxt 999\n"
    "procs_running 3\n";

TEST(ThreadBudget, ParsesTheListedCpusOfProcStat) {
  const CpuTicks all = parse_proc_stat(kStat);
  ASSERT_TRUE(all.valid);
  EXPECT_EQ(all.cpus, 3) << "the aggregate 'cpu' line is not a CPU";
  EXPECT_DOUBLE_EQ(all.busy, 152 + 313 + 752);  // user + nice + system + irq + softirq; steal left out
  EXPECT_DOUBLE_EQ(all.total, all.busy + 5000 + 40);
  const CpuTicks some = parse_proc_stat(kStat, "101");
  EXPECT_EQ(some.cpus, 2);
  EXPECT_DOUBLE_EQ(some.busy, 152 + 752);
  EXPECT_DOUBLE_EQ(some.total, 152 + 752 + 1000 + 10 + 2000 + 10);
  EXPECT_FALSE(parse_proc_stat("cpu  1 2 3 4\nintr 5\n").valid);
  EXPECT_FALSE(parse_proc_stat("cpu0 1 2 x 4 5 6 7\n").valid) << "a malformed line is skipped";
}

TEST(ThreadBudget, LeavesTheCoresOthersUse) {
  EXPECT_EQ(threads_for(2, 0.0), 2);
  EXPECT_EQ(threads_for(2, 0.2), 2) << "background noise keeps every core";
  EXPECT_EQ(threads_for(2, 0.67), 1) << "a busy process squeezed by our threads still takes its core";
  EXPECT_EQ(threads_for(2, 1.0), 1);
  EXPECT_EQ(threads_for(2, 2.6), 1) << "never fewer than one";
  EXPECT_EQ(threads_for(16, 3.0), 13);
  EXPECT_EQ(threads_for(16, 3.4), 12);
  EXPECT_EQ(threads_for(8, std::nan("")), 8);
  EXPECT_EQ(threads_for(0, 0.0), 1);
}

// Calls adapt_threads for `seconds` while this process sleeps between calls.
void watch(double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    adapt_threads();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

TEST(ThreadBudget, SeesABusyProcessAndGivesWayUnlessThreadsAreFixed) {
  ASSERT_EQ(std::getenv("OMP_NUM_THREADS"), nullptr) << "OMP_NUM_THREADS turns the adaptation off";
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    volatile unsigned long spins = 0;
    for (;;) spins = spins + 1;
  }
  request_threads(1);
  watch(0.3);
  EXPECT_EQ(omp_get_max_threads(), 1) << "--threads 1 stays";
  request_threads(0);
  watch(0.5);
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  // This process slept, so the child's core (less what other tests running beside took) is the
  // CPU time seen elsewhere.
  EXPECT_GT(busy_elsewhere(), 0.5);
  EXPECT_EQ(omp_get_max_threads(), threads_for(omp_get_num_procs(), busy_elsewhere()));
  if (omp_get_num_procs() == 2) {
    EXPECT_EQ(omp_get_max_threads(), 1);
  }
}

// Leaves whose sum depends on the order of the additions (magnitudes from 1e-4 to 1e4), so a wrong
// combination order shows up as different bits.
std::vector<std::vector<float>> order_sensitive_leaves(int leaves, long n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1, 1);
  std::uniform_int_distribution<int> e(-4, 4);
  std::vector<std::vector<float>> v(static_cast<size_t>(leaves), std::vector<float>(static_cast<size_t>(n)));
  for (auto& leaf : v)
    for (auto& x : leaf) x = u(rng) * std::pow(10.0f, float(e(rng)));
  return v;
}

TEST(OrderedSum, OwnedSubtreesPartitionTheLeavesByOwner) {
  for (int leaves = 1; leaves <= 40; ++leaves)
    for (int ranks = 1; ranks <= 9; ++ranks) {
      const auto nodes = owned_subtrees(leaves, ranks);
      int next = 0;
      for (const TreeNode& t : nodes) {
        EXPECT_EQ(t.lo, next) << leaves << " leaves, " << ranks << " ranks";
        next = t.hi;
        EXPECT_GE(t.lo, leaf_begin(leaves, ranks, t.owner));
        EXPECT_LE(t.hi, leaf_begin(leaves, ranks, t.owner + 1));
      }
      EXPECT_EQ(next, leaves);
      // A rank count that splits the tree at its own nodes gives one subtree per rank.
      if (ranks == 2 && leaves % 2 == 0) {
        EXPECT_EQ(nodes.size(), 2u);
      }
    }
}

TEST(OrderedSum, AnySplitOverRanksGivesTheOneProcessBits) {
  const long n = 257;
  bool order_matters = false;
  for (int leaves : {1, 2, 3, 5, 8, 13, 16}) {
    const auto v = order_sensitive_leaves(leaves, n);
    auto leaf = [&](int i, float* out) { std::memcpy(out, v[size_t(i)].data(), sizeof(float) * size_t(n)); };
    std::vector<float> one(static_cast<size_t>(n)), fold(static_cast<size_t>(n), 0.0f);
    tree_sum(0, leaves, n, leaf, one.data());
    for (const auto& l : v)
      for (long k = 0; k < n; ++k) fold[size_t(k)] += l[size_t(k)];
    order_matters |= std::memcmp(one.data(), fold.data(), sizeof(float) * size_t(n)) != 0;
    for (int ranks = 1; ranks <= 6; ++ranks) {
      // What each simulated rank sends: the sums of the subtrees it owns.
      const auto nodes = owned_subtrees(leaves, ranks);
      std::vector<std::vector<float>> sums;
      std::vector<const float*> ptrs;
      for (const TreeNode& t : nodes) {
        sums.emplace_back(static_cast<size_t>(n));
        tree_sum(t.lo, t.hi, n, leaf, sums.back().data());
      }
      for (const auto& s : sums) ptrs.push_back(s.data());
      std::vector<float> got(static_cast<size_t>(n));
      combine_subtrees(leaves, ranks, ptrs, n, got.data());
      EXPECT_EQ(std::memcmp(got.data(), one.data(), sizeof(float) * size_t(n)), 0) << leaves << " leaves over " << ranks << " ranks";
    }
    // Without MPI the allreduce is the one-process tree.
    std::vector<float> all(static_cast<size_t>(n));
    ordered_allreduce(leaves, n, leaf, all.data());
    EXPECT_EQ(std::memcmp(all.data(), one.data(), sizeof(float) * size_t(n)), 0);
  }
  EXPECT_TRUE(order_matters) << "the leaves do not test the order: a plain fold gives the same bits";
}

}  // namespace
}  // namespace nrmf::parallel
