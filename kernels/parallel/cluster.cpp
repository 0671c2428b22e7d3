// MPI behind the cluster interface (cluster.hpp); without NRMF_HAVE_MPI a cluster of one.
#include "kernels/parallel/cluster.hpp"

#include <algorithm>
#include <cstdlib>

#ifdef NRMF_HAVE_MPI
#include <mpi.h>
#endif

namespace nrmf::parallel {

#ifdef NRMF_HAVE_MPI

namespace {
bool g_started = false;
}

bool mpi_built() { return true; }

std::string mpi_library() {
  char v[MPI_MAX_LIBRARY_VERSION_STRING];
  int n = 0;
  MPI_Get_library_version(v, &n);
  std::string s(v, size_t(n));
  const size_t cut = s.find_first_of(",\n");
  return cut == std::string::npos ? s : s.substr(0, cut);
}

void start_cluster(int* argc, char*** argv) {
  // A launcher leaves its mark in the environment; a plain run stays a process of its own (no
  // MPI start-up, no singleton init).
  const bool launched =
      std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") || std::getenv("PMI_SIZE") || std::getenv("PMI_RANK");
  if (!launched || g_started) return;
  MPI_Init(argc, argv);
  g_started = true;
}

void stop_cluster() {
  if (!g_started) return;
  MPI_Finalize();
  g_started = false;
}

int cluster_rank() {
  int r = 0;
  if (g_started) MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

int cluster_size() {
  int n = 1;
  if (g_started) MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

void cluster_barrier() {
  if (g_started) MPI_Barrier(MPI_COMM_WORLD);
}

std::vector<std::string> gather_to_root(const std::string& mine) {
  if (!g_started) return {mine};
  const int n = cluster_size(), me = cluster_rank();
  int len = int(mine.size());
  std::vector<int> lens(static_cast<size_t>(n)), offsets(static_cast<size_t>(n));
  MPI_Gather(&len, 1, MPI_INT, lens.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::string all;
  if (me == 0) {
    int total = 0;
    for (int r = 0; r < n; ++r) offsets[size_t(r)] = total, total += lens[size_t(r)];
    all.resize(size_t(total));
  }
  MPI_Gatherv(mine.data(), len, MPI_CHAR, all.data(), lens.data(), offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
  if (me != 0) return {};
  std::vector<std::string> out;
  for (int r = 0; r < n; ++r) out.push_back(all.substr(size_t(offsets[size_t(r)]), size_t(lens[size_t(r)])));
  return out;
}

long sum_over_ranks(long mine) {
  if (!g_started) return mine;
  long total = 0;
  MPI_Allreduce(&mine, &total, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  return total;
}

bool broadcast_flag(bool root_value) {
  if (!g_started) return root_value;
  int v = root_value ? 1 : 0;
  MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return v != 0;
}

void broadcast_floats(std::vector<float>& v) {
  if (!g_started) return;
  long n = long(v.size());
  MPI_Bcast(&n, 1, MPI_LONG, 0, MPI_COMM_WORLD);
  v.resize(size_t(n));
  // In pieces: MPI counts are int.
  const long piece = 1L << 28;
  for (long at = 0; at < n; at += piece) MPI_Bcast(v.data() + at, int(std::min(piece, n - at)), MPI_FLOAT, 0, MPI_COMM_WORLD);
}

namespace {
template <class T>
std::vector<T> exchange_typed(const std::vector<T>& send, const std::vector<long>& counts, std::vector<long>* recv_counts,
                              MPI_Datatype type) {
  const int N = cluster_size();
  std::vector<int> sc(static_cast<size_t>(N)), sd(static_cast<size_t>(N)), rc(static_cast<size_t>(N)), rd(static_cast<size_t>(N));
  int at = 0;
  for (int r = 0; r < N; ++r) sc[size_t(r)] = int(counts[size_t(r)]), sd[size_t(r)] = at, at += sc[size_t(r)];
  MPI_Alltoall(sc.data(), 1, MPI_INT, rc.data(), 1, MPI_INT, MPI_COMM_WORLD);
  int total = 0;
  for (int r = 0; r < N; ++r) rd[size_t(r)] = total, total += rc[size_t(r)];
  std::vector<T> recv(static_cast<size_t>(total));
  MPI_Alltoallv(send.data(), sc.data(), sd.data(), type, recv.data(), rc.data(), rd.data(), type, MPI_COMM_WORLD);
  recv_counts->assign(rc.begin(), rc.end());
  return recv;
}
}  // namespace

std::vector<float> exchange(const std::vector<float>& send, const std::vector<long>& counts, std::vector<long>* recv_counts) {
  if (!g_started) return *recv_counts = counts, send;
  return exchange_typed(send, counts, recv_counts, MPI_FLOAT);
}

std::vector<long> exchange(const std::vector<long>& send, const std::vector<long>& counts, std::vector<long>* recv_counts) {
  if (!g_started) return *recv_counts = counts, send;
  return exchange_typed(send, counts, recv_counts, MPI_LONG);
}

struct SharedCounter::Impl {
  MPI_Win win;
  long* value = nullptr;
};

SharedCounter::SharedCounter() {
  if (!g_started) return;
  impl_ = new Impl;
  const bool root = cluster_rank() == 0;
  MPI_Win_allocate(root ? MPI_Aint(sizeof(long)) : 0, sizeof(long), MPI_INFO_NULL, MPI_COMM_WORLD, &impl_->value, &impl_->win);
  if (root) {
    MPI_Win_lock(MPI_LOCK_EXCLUSIVE, 0, 0, impl_->win);
    *impl_->value = 0;
    MPI_Win_unlock(0, impl_->win);
  }
  MPI_Barrier(MPI_COMM_WORLD);
}

SharedCounter::~SharedCounter() {
  if (!impl_) return;
  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Win_free(&impl_->win);
  delete impl_;
}

long SharedCounter::next() {
  if (!impl_) return local_++;
  const long one = 1;
  long got = 0;
  MPI_Win_lock(MPI_LOCK_SHARED, 0, 0, impl_->win);
  MPI_Fetch_and_op(&one, &got, MPI_LONG, 0, 0, MPI_SUM, impl_->win);
  MPI_Win_unlock(0, impl_->win);
  return got;
}

#else

bool mpi_built() { return false; }
std::string mpi_library() { return ""; }
void start_cluster(int*, char***) {}
void stop_cluster() {}
int cluster_rank() { return 0; }
int cluster_size() { return 1; }
void cluster_barrier() {}
std::vector<std::string> gather_to_root(const std::string& mine) { return {mine}; }
long sum_over_ranks(long mine) { return mine; }
bool broadcast_flag(bool root_value) { return root_value; }
void broadcast_floats(std::vector<float>&) {}
std::vector<float> exchange(const std::vector<float>& send, const std::vector<long>& counts, std::vector<long>* recv_counts) {
  *recv_counts = counts;
  return send;
}
std::vector<long> exchange(const std::vector<long>& send, const std::vector<long>& counts, std::vector<long>* recv_counts) {
  *recv_counts = counts;
  return send;
}
struct SharedCounter::Impl {};
SharedCounter::SharedCounter() {}
SharedCounter::~SharedCounter() {}
long SharedCounter::next() { return local_++; }

#endif

}  // namespace nrmf::parallel
