// Adaptive OpenMP thread count (docs/performance.md): the CPU time other processes took
// on this process's CPUs since the last sample, from /proc/stat minus this process's own time.
#include "kernels/parallel/thread_budget.hpp"

#include <omp.h>
#include <sched.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <mutex>
#include <sstream>

namespace nrmf::parallel {

namespace {

// The first look comes soon (a short task's set-up should not spin beside a busy process); later
// ones every 100 ms, since /proc/stat counts in 10 ms ticks.
constexpr double kFirstIntervalS = 0.03, kIntervalS = 0.1;

struct State {
  std::mutex mu;
  int requested = 0;  // 0: adapt
  bool env_fixed = std::getenv("OMP_NUM_THREADS") != nullptr;
  int cores = 0;
  std::string cpus;
  CpuTicks last;
  double last_own_s = 0, last_wall_s = 0, busy_elsewhere = -1;
  int applied = 0;
};

State& state() {
  static State s;
  return s;
}

double own_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double wall_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// The CPUs this process may run on, as '1'/'0' per CPU index.
std::string affinity() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) != 0) return "";
  std::string bits;
  for (int c = 0; c < CPU_SETSIZE; ++c) bits += CPU_ISSET(c, &set) ? '1' : '0';
  return bits;
}

CpuTicks read_ticks(const std::string& cpus) {
  std::ifstream f("/proc/stat");
  if (!f) return {};
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_proc_stat(ss.str(), cpus);
}

}  // namespace

CpuTicks parse_proc_stat(const std::string& text, const std::string& cpus) {
  CpuTicks t;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.size() < 4 || line.compare(0, 3, "cpu") != 0 || line[3] < '0' || line[3] > '9') continue;
    std::istringstream ls(line.substr(3));
    long id = -1;
    double user = 0, nice = 0, sys = 0, idle = 0, iowait = 0, irq = 0, softirq = 0;
    if (!(ls >> id >> user >> nice >> sys >> idle >> iowait >> irq >> softirq)) continue;
    if (!cpus.empty() && (id < 0 || size_t(id) >= cpus.size() || cpus[size_t(id)] != '1')) continue;
    const double busy = user + nice + sys + irq + softirq;
    t.busy += busy;
    t.total += busy + idle + iowait;
    t.cpus += 1;
    t.valid = true;
  }
  return t;
}

int threads_for(int cores, double busy_elsewhere) {
  if (cores < 1) return 1;
  if (!(busy_elsewhere > 0)) return cores;
  const int taken = int(std::ceil(busy_elsewhere - 1.0 / 3.0));
  return std::max(1, cores - std::max(0, taken));
}

void request_threads(int threads) {
  State& s = state();
  std::lock_guard<std::mutex> lock(s.mu);
  s.requested = threads;
  if (threads > 0) omp_set_num_threads(threads);
}

int requested_threads() {
  State& s = state();
  std::lock_guard<std::mutex> lock(s.mu);
  return s.requested;
}

void adapt_threads() {
  State& s = state();
  std::lock_guard<std::mutex> lock(s.mu);
  if (s.env_fixed) return;
  // omp_set_num_threads sets the calling thread's count only, so each caller (a Python thread of
  // the module too) is given the count here, not just the first.
  const auto apply = [](int n) {
    if (omp_get_max_threads() != n) omp_set_num_threads(n);
  };
  if (s.requested > 0) return apply(s.requested);
  const double now = wall_s();
  if (s.cores == 0) {
    s.cores = omp_get_num_procs();
    s.cpus = affinity();
    s.applied = s.cores;
  } else if (now - s.last_wall_s < (s.busy_elsewhere < 0 ? kFirstIntervalS : kIntervalS)) {
    return apply(s.applied);
  }
  const CpuTicks ticks = read_ticks(s.cpus);
  const double own = own_cpu_s();
  if (ticks.valid && s.last.valid && ticks.total > s.last.total) {
    // The busy share of the listed CPUs' ticks, in cores (ticks are coarse: 10 ms), minus ours.
    const double busy_cores = (ticks.busy - s.last.busy) / (ticks.total - s.last.total) * double(ticks.cpus);
    const double own_cores = (own - s.last_own_s) / (now - s.last_wall_s);
    const double sample = std::max(0.0, busy_cores - own_cores);
    s.busy_elsewhere = s.busy_elsewhere < 0 ? sample : 0.5 * (s.busy_elsewhere + sample);
    s.applied = threads_for(s.cores, s.busy_elsewhere);
  }
  apply(s.applied);
  s.last = ticks;
  s.last_own_s = own;
  s.last_wall_s = now;
}

double busy_elsewhere() {
  State& s = state();
  std::lock_guard<std::mutex> lock(s.mu);
  return s.busy_elsewhere;
}

}  // namespace nrmf::parallel
