// Per-frame loops of the TTO energies: frames run in parallel and per-frame results are summed in
// frame order afterwards, so every thread count gives the same bits (docs/robustness.md).
#pragma once

#include <vector>

namespace nrmf::tto {

template <typename F>
void for_frames(int T, F f) {
#pragma omp parallel for schedule(static) if (T >= 32)
  for (int t = 0; t < T; ++t) f(t);
}

inline double sum(const std::vector<double>& e) {
  double s = 0;
  for (double x : e) s += x;
  return s;
}

}  // namespace nrmf::tto
