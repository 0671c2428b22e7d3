// libFuzzer harness: AMASS .npz archives (ZIP container, inflation, CRC, the npy members) and their
// import onto the canonical body with its default bone lengths.
#include <cstdint>
#include <string>

#include "host/import/amass.hpp"
#include "kernels/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const nrmf::AmassBody body = [] {
    nrmf::AmassBody b;
    const nrmf::Skeleton& s = nrmf::canonical_body();
    b.rest.resize(size_t(s.size()));
    for (int j = 0; j < s.size(); ++j) b.rest[size_t(j)] = (j ? b.rest[size_t(s.parents[j])] : Eigen::Vector3d::Zero()) + s.offsets[size_t(j)];
    return b;
  }();
  try {
    nrmf::amass_motion(nrmf::npz::parse(std::string(reinterpret_cast<const char*>(data), size), "fuzz.npz"), body, "fuzz.npz");
  } catch (const nrmf::Error&) {
  }
  return 0;
}
