// The adaptive thread count (kernels/parallel/thread_budget): /proc/stat parsing on a known text,
// the rule from busy cores to threads, and a live check with a busy child process beside it.
#include <gtest/gtest.h>
#include <omp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <thread>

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

}  // namespace
}  // namespace nrmf::parallel
