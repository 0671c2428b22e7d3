// libFuzzer harness: the CAM.json reader; a camera that parses must project a point in front of it.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "host/io/camera.hpp"
#include "kernels/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nrmf::Camera c;
  try {
    c = nrmf::parse_camera(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
  } catch (const nrmf::Error&) {
    return 0;
  }
  // The point one metre in front of the camera centre.
  const Eigen::Vector3d X = c.R.transpose() * (Eigen::Vector3d(0, 0, 1) - c.t);
  if (!c.project(X).allFinite() || !c.project_jacobian(X).allFinite()) std::abort();
  return 0;
}
