// Exact L2 k-nearest-neighbour search over float vectors, backed by faiss (IndexFlatL2). faiss is
// kept inside knn.cpp: its headers define a macro `I` that would leak into everything else.
#pragma once

#include <cstdint>
#include <memory>

namespace nrmf {

class KnnIndex {
 public:
  KnnIndex(int dim, const float* data, long n);
  ~KnnIndex();
  KnnIndex(const KnnIndex&) = delete;
  KnnIndex& operator=(const KnnIndex&) = delete;
  // labels: nq x k row indices into the data, nearest first (-1 when fewer than k exist);
  // distances (optional): their squared L2 distances (+inf for -1).
  void search(const float* queries, long nq, int k, int64_t* labels, float* distances = nullptr) const;
  long size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nrmf
