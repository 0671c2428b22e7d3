// libFuzzer harness: the NPY reader; a finite array that parses must round-trip exactly through
// float64 (the writer refuses non-finite values, which is checked too).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "host/io/npy.hpp"
#include "kernels/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nrmf::npy::Array a;
  try {
    a = nrmf::npy::parse(std::string(reinterpret_cast<const char*>(data), size), "fuzz.npy");
    nrmf::npy::require_shape(a, {-1, 22, 3}, "fuzz.npy");
    nrmf::npy::require_finite(a, "fuzz.npy");
  } catch (const nrmf::Error&) {
    if (a.data.empty()) return 0;
  }
  if (!std::all_of(a.data.begin(), a.data.end(), [](double v) { return std::isfinite(v); })) {
    try {
      nrmf::npy::format(a, true);
    } catch (const nrmf::Error&) {
      return 0;
    }
    std::abort();
  }
  const nrmf::npy::Array b = nrmf::npy::parse(nrmf::npy::format(a, true), "round-trip");
  if (b.shape != a.shape || b.data.size() != a.data.size() ||
      (!a.data.empty() && std::memcmp(b.data.data(), a.data.data(), a.data.size() * sizeof(double)) != 0))
    std::abort();
  return 0;
}
