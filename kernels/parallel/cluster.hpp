// The processes of one run under mpirun or srun (docs/scale.md): MPI when the build has
// it and a launcher started this process, else a cluster of one, so every caller works unchanged
// without MPI. Reductions run in rank order, so results do not depend on timing.
#pragma once

#include <string>
#include <vector>

namespace nrmf::parallel {

bool mpi_built();
// "Open MPI v4.1.4, ..." when built with MPI, else empty.
std::string mpi_library();
// MPI_Init when a launcher (mpirun, srun) set this process up, else nothing; stop() finalises.
void start_cluster(int* argc, char*** argv);
void stop_cluster();
int cluster_rank();  // 0 without MPI
int cluster_size();  // 1 without MPI
void cluster_barrier();
// Every rank's string at rank 0, in rank order (empty elsewhere).
std::vector<std::string> gather_to_root(const std::string& mine);
// The integer sum over ranks, on every rank.
long sum_over_ranks(long mine);
// Rank 0's value on every rank (sizes included).
bool broadcast_flag(bool root_value);
void broadcast_floats(std::vector<float>& v);
// send holds counts[s] values for rank s, in rank order; returns what every rank sent this one, in
// rank order, with recv_counts[r] from rank r (MPI_Alltoallv).
std::vector<float> exchange(const std::vector<float>& send, const std::vector<long>& counts, std::vector<long>* recv_counts);
std::vector<long> exchange(const std::vector<long>& send, const std::vector<long>& counts, std::vector<long>* recv_counts);

// 0, 1, 2, ... handed out across all ranks, each value once (rank 0 holds the counter; one-sided
// fetch-and-add): inputs dealt dynamically so one long file does not hold back the rest.
class SharedCounter {
 public:
  SharedCounter();   // collective
  ~SharedCounter();  // collective
  SharedCounter(const SharedCounter&) = delete;
  SharedCounter& operator=(const SharedCounter&) = delete;
  long next();

 private:
  struct Impl;
  Impl* impl_ = nullptr;
  long local_ = 0;
};

}  // namespace nrmf::parallel
