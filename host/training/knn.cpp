// faiss-backed exact L2 search (DESIGN §6/§7: NRDF's candidate search; libfaiss-dev 1.7.3).
#include "host/training/knn.hpp"

#include <faiss/IndexFlat.h>

#include <limits>
#include <vector>

namespace nrmf {

struct KnnIndex::Impl {
  explicit Impl(int d) : index(d) {}
  faiss::IndexFlatL2 index;
};

KnnIndex::KnnIndex(int dim, const float* data, long n) : impl_(std::make_unique<Impl>(dim)) { impl_->index.add(n, data); }
KnnIndex::~KnnIndex() = default;

long KnnIndex::size() const { return long(impl_->index.ntotal); }

void KnnIndex::search(const float* queries, long nq, int k, int64_t* labels, float* distances) const {
  std::vector<float> dist(size_t(nq) * k);
  std::vector<faiss::Index::idx_t> lab(size_t(nq) * k);
  impl_->index.search(nq, queries, k, dist.data(), lab.data());
  for (size_t i = 0; i < lab.size(); ++i) labels[i] = int64_t(lab[i]);
  if (distances)
    for (size_t i = 0; i < lab.size(); ++i) distances[i] = lab[i] < 0 ? std::numeric_limits<float>::infinity() : dist[i];
}

}  // namespace nrmf
