// CRC-32 (zlib's) over buffers of any size: the model file's weight checksums (docs/model-format.md)
// and the benchmarks' record of the model file they ran.
#pragma once

#include <zlib.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>

namespace nrmf::io {

// The CRC-32 of `bytes` bytes at `data` continued from `crc` (0 to start).
inline uint32_t crc32_update(uint32_t crc, const void* data, size_t bytes) {
  const auto* p = static_cast<const Bytef*>(data);
  uLong c = crc;
  // zlib's crc32 takes a uInt length: feed it in slices.
  for (size_t done = 0; done < bytes;) {
    const uInt step = uInt(std::min<size_t>(bytes - done, size_t(1) << 30));
    c = ::crc32(c, p + done, step);
    done += step;
  }
  return uint32_t(c);
}

}  // namespace nrmf::io
