// libFuzzer harness: AMASS .npz archives (ZIP container, inflation, CRC, the npy members) and their
// import onto the canonical body with its default bone lengths.
#include <cstdint>
#include <string>

#include "host/import/amass.hpp"
#include "kernels/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const nrmf::AmassBody body = nrmf::amass_body_of(nrmf::canonical_body());
  try {
    nrmf::amass_motion(nrmf::npz::parse(std::string(reinterpret_cast<const char*>(data), size), "fuzz.npz"), body, "fuzz.npz");
  } catch (const nrmf::Error&) {
  }
  return 0;
}
