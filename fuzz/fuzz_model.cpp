// libFuzzer harness: the model file reader (HDF5 container, then every check of load_model and
// of the motion library it reads on first use).
// The bytes go through a file because HDF5 opens paths; /dev/shm keeps that in memory.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "host/model/model.hpp"
#include "kernels/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/dev/shm/nrmf_fuzz_model_" + std::to_string(::getpid()) + ".h5";
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    const nrmf::Model m = nrmf::load_model(path);
    if (m.motion_library) m.motion_library->clips();  // read on first use: its checks too
  } catch (const nrmf::Error&) {
  }
  std::remove(path.c_str());
  return 0;
}
