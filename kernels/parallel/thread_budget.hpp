// How many OpenMP threads nrmf uses when the user does not say (docs/performance.md):
// all of its cores on an idle machine, fewer while other processes keep some of them busy.
#pragma once

#include <string>

namespace nrmf::parallel {

// Busy and total CPU time (clock ticks) over a set of CPUs, read from /proc/stat.
struct CpuTicks {
  double busy = 0, total = 0;
  int cpus = 0;
  bool valid = false;
};

// Sums the "cpuN" lines of a /proc/stat text whose N is in `cpus` (a bit per CPU, empty: all).
// Busy is user + nice + system + irq + softirq; steal counts as neither busy nor idle.
CpuTicks parse_proc_stat(const std::string& text, const std::string& cpus = "");

// Threads to use on `cores` cores when others keep `busy_elsewhere` cores busy: the cores left,
// rounded, at least 1. A fraction of a core counts once it exceeds a third, because a thread that
// shares its core with a busy process stalls every barrier of the other threads.
int threads_for(int cores, double busy_elsewhere);

// A fixed thread count (--threads N) turns the adaptation off; 0 restores it. OMP_NUM_THREADS
// in the environment also turns it off.
void request_threads(int threads);
// The count request_threads last fixed (0: adapting).
int requested_threads();

// Re-reads the load at most every 100 ms (the first time after 30 ms) and sets omp_set_num_threads for the calling thread's
// next parallel regions. Long loops (optimiser steps, training steps) call it; cheap otherwise.
void adapt_threads();

// The CPU share (in cores) other processes used on this process's CPUs over the last sample, or
// a negative number before the second sample. For `nrmf info` and the metrics.
double busy_elsewhere();

}  // namespace nrmf::parallel
