// .npz reader and writer over the ZIP format (PKWARE APPNOTE 6.3: local headers, central directory,
// end-of-central-directory record); inflation and CRC-32 by zlib.
#include "host/io/npz.hpp"

#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "host/io/text_file.hpp"
#include "kernels/error.hpp"

namespace nrmf::npz {

namespace {

[[noreturn]] void bad(const std::string& source, const std::string& why) { throw Error(source + ": not a readable .npz archive: " + why); }

uint32_t u16(const std::string& b, size_t at) { return uint32_t(uint8_t(b[at])) | uint32_t(uint8_t(b[at + 1])) << 8; }
uint32_t u32(const std::string& b, size_t at) { return u16(b, at) | u16(b, at + 2) << 16; }

void put16(std::string& b, uint32_t v) {
  b += char(v & 0xff);
  b += char((v >> 8) & 0xff);
}
void put32(std::string& b, uint32_t v) {
  put16(b, v & 0xffff);
  put16(b, v >> 16);
}

constexpr uint32_t kLocal = 0x04034b50, kCentral = 0x02014b50, kEnd = 0x06054b50;
constexpr size_t kMaxMembers = 4096;
constexpr size_t kMaxBytes = size_t(1) << 30;  // per archive, inflated

std::string inflate_raw(const char* data, size_t n, size_t expected, const std::string& source, const std::string& name) {
  std::string out(expected, '\0');
  z_stream z{};
  if (inflateInit2(&z, -MAX_WBITS) != Z_OK) bad(source, "zlib cannot start");
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
  z.avail_in = uInt(n);
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = uInt(expected);
  const int rc = inflate(&z, Z_FINISH);
  const size_t produced = z.total_out;
  inflateEnd(&z);
  if (rc != Z_STREAM_END || produced != expected) bad(source, "member '" + name + "' does not inflate to its declared size");
  return out;
}

}  // namespace

Members parse(const std::string& b, const std::string& source) {
  if (b.size() < 22) bad(source, "too short for a ZIP file");
  // The end record is the last 22 bytes plus an archive comment of at most 64 KiB.
  size_t end = std::string::npos;
  for (size_t p = b.size() - 22 + 1; p-- > 0 && b.size() - p <= 22 + 65535;)
    if (u32(b, p) == kEnd) {
      end = p;
      break;
    }
  if (end == std::string::npos) bad(source, "no end-of-central-directory record");
  const size_t count = u16(b, end + 10), cd_size = u32(b, end + 12), cd_offset = u32(b, end + 16);
  if (count == 0xffff || cd_offset == 0xffffffff) bad(source, "ZIP64 archives are not supported");
  if (count > kMaxMembers) bad(source, "more than 4096 members");
  if (cd_offset > end || cd_size > end - cd_offset) bad(source, "central directory lies outside the file");
  Members out;
  size_t p = cd_offset, total = 0;
  for (size_t i = 0; i < count; ++i) {
    if (p + 46 > end || u32(b, p) != kCentral) bad(source, "damaged central directory");
    const uint32_t method = u16(b, p + 10), crc = u32(b, p + 16);
    const size_t csize = u32(b, p + 20), usize = u32(b, p + 24);
    const size_t nlen = u16(b, p + 28), xlen = u16(b, p + 30), clen = u16(b, p + 32);
    const size_t local = u32(b, p + 42);
    if (p + 46 + nlen > end) bad(source, "damaged central directory");
    std::string name = b.substr(p + 46, nlen);
    p += 46 + nlen + xlen + clen;
    if (csize == 0xffffffff || usize == 0xffffffff || local == 0xffffffff) bad(source, "ZIP64 members are not supported");
    if (local + 30 > b.size() || u32(b, local) != kLocal) bad(source, "member '" + name + "' has no local header");
    const size_t data = local + 30 + u16(b, local + 26) + u16(b, local + 28);
    if (data > b.size() || csize > b.size() - data) bad(source, "member '" + name + "' is truncated");
    // Deflate expands at most about 1032:1: a larger claim is a bomb, refused before allocating.
    total += usize;
    if (total > kMaxBytes || (method == 8 && usize > csize * 1100 + 1024) || (method == 0 && usize != csize))
      bad(source, "member '" + name + "' declares an implausible size");
    std::string bytes;
    if (method == 0)
      bytes = b.substr(data, csize);
    else if (method == 8)
      bytes = inflate_raw(b.data() + data, csize, usize, source, name);
    else
      bad(source, "member '" + name + "' uses compression method " + std::to_string(method) + " (only stored or deflate)");
    if (uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), uInt(bytes.size()))) != crc)
      bad(source, "member '" + name + "' fails its CRC check (the file is corrupted)");
    if (name.size() > 4 && name.compare(name.size() - 4, 4, ".npy") == 0) name.resize(name.size() - 4);
    out[name] = std::move(bytes);
  }
  return out;
}

Members read(const std::string& path) { return parse(io::read_file(path), path); }

std::string format(const Members& members, bool compress) {
  std::string out, central;
  for (const auto& [key, bytes] : members) {
    const std::string name = key + ".npy";
    const uint32_t crc = uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), uInt(bytes.size())));
    std::string data = bytes;
    if (compress) {
      std::vector<Bytef> buf(compressBound(uLong(bytes.size())) + 64);
      z_stream z{};
      deflateInit2(&z, Z_BEST_SPEED, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY);
      z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
      z.avail_in = uInt(bytes.size());
      z.next_out = buf.data();
      z.avail_out = uInt(buf.size());
      deflate(&z, Z_FINISH);
      data.assign(reinterpret_cast<const char*>(buf.data()), z.total_out);
      deflateEnd(&z);
    }
    const uint32_t offset = uint32_t(out.size()), usize = uint32_t(bytes.size()), csize = uint32_t(data.size());
    auto header = [&](std::string& h, bool is_central) {
      put32(h, is_central ? kCentral : kLocal);
      if (is_central) put16(h, 20);
      put16(h, 20);
      put16(h, 0);
      put16(h, compress ? 8 : 0);
      put16(h, 0);
      put16(h, 0x21);
      put32(h, crc);
      put32(h, csize);
      put32(h, usize);
      put16(h, uint32_t(name.size()));
      put16(h, 0);
      if (is_central) {
        put16(h, 0);
        put16(h, 0);
        put16(h, 0);
        put32(h, 0);
        put32(h, offset);
      }
      h += name;
    };
    header(out, false);
    out += data;
    header(central, true);
  }
  const uint32_t cd_offset = uint32_t(out.size());
  out += central;
  put32(out, kEnd);
  put16(out, 0);
  put16(out, 0);
  put16(out, uint32_t(members.size()));
  put16(out, uint32_t(members.size()));
  put32(out, uint32_t(central.size()));
  put32(out, cd_offset);
  put16(out, 0);
  return out;
}

}  // namespace nrmf::npz
