// libFuzzer harness: BVH parsing, frame evaluation and the import to the canonical body (what
// `nrmf convert` does); a file that parses must also survive a write/read round trip.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "host/import/import.hpp"
#include "host/io/bvh.hpp"
#include "kernels/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nrmf::bvh::File f;
  try {
    f = nrmf::bvh::parse(text, "fuzz.bvh");
  } catch (const nrmf::Error&) {
    return 0;
  }
  std::vector<nrmf::Quatd> r(f.joints.size());
  std::vector<Eigen::Vector3d> t(f.joints.size());
  for (int k = 0; k < f.frames; ++k) nrmf::bvh::evaluate(f, k, r.data(), t.data());
  const nrmf::bvh::File again = nrmf::bvh::parse(nrmf::bvh::format(f), "round-trip");
  if (again.joints.size() != f.joints.size() || again.frames != f.frames) std::abort();
  try {
    nrmf::import_bvh(f, "fuzz.bvh");
  } catch (const nrmf::Error&) {
  }
  return 0;
}
