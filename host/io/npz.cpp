// .npz reader and writer over libzip: sizes, member count and compression methods are
// checked from the central directory before anything is inflated; libzip verifies each CRC.
#include "host/io/npz.hpp"

#include <zip.h>

#include <cstdint>
#include <memory>

#include "host/io/text_file.hpp"
#include "kernels/error.hpp"

namespace nrmf::npz {

namespace {

[[noreturn]] void bad(const std::string& source, const std::string& why) { throw Error(source + ": not a readable .npz archive: " + why); }

constexpr zip_int64_t kMaxMembers = 4096;
constexpr zip_uint64_t kMaxBytes = zip_uint64_t(1) << 30;  // per archive, inflated

struct ArchiveCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
struct FileCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};
using Archive = std::unique_ptr<zip_t, ArchiveCloser>;

std::string error_text(int code) {
  zip_error_t e;
  zip_error_init_with_code(&e, code);
  std::string s = zip_error_strerror(&e);
  zip_error_fini(&e);
  return s;
}

// What a libzip error on opening means to a user; "end-of-central-directory" names what a
// truncated download lacks.
std::string open_error(int code) {
  switch (code) {
    case ZIP_ER_NOZIP:
      return "no end-of-central-directory record (not a ZIP file, or truncated)";
    case ZIP_ER_INCONS:
      return "damaged central directory";
    default:
      return "libzip: " + error_text(code);
  }
}

}  // namespace

Members parse(const std::string& bytes, const std::string& source) {
  zip_error_t err;
  zip_error_init(&err);
  // The buffer source reads `bytes` in place (freep 0); the archive does not outlive this call.
  zip_source_t* src = zip_source_buffer_create(bytes.data(), bytes.size(), 0, &err);
  if (!src) bad(source, "libzip: " + std::string(zip_error_strerror(&err)));
  Archive z(zip_open_from_source(src, ZIP_RDONLY, &err));
  if (!z) {
    const int code = zip_error_code_zip(&err);
    zip_source_free(src);
    zip_error_fini(&err);
    bad(source, open_error(code));
  }
  zip_error_fini(&err);
  const zip_int64_t count = zip_get_num_entries(z.get(), 0);
  if (count > kMaxMembers) bad(source, "more than 4096 members");
  Members out;
  zip_uint64_t total = 0;
  for (zip_int64_t i = 0; i < count; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(z.get(), zip_uint64_t(i), 0, &st) != 0 || !(st.valid & ZIP_STAT_NAME) || !(st.valid & ZIP_STAT_SIZE) ||
        !(st.valid & ZIP_STAT_COMP_SIZE) || !(st.valid & ZIP_STAT_COMP_METHOD))
      bad(source, "damaged central directory");
    std::string name = st.name;
    if (st.comp_method != ZIP_CM_STORE && st.comp_method != ZIP_CM_DEFLATE)
      bad(source, "member '" + name + "' uses compression method " + std::to_string(st.comp_method) + " (only stored or deflate)");
    // Deflate expands at most about 1032:1: a larger claim is a bomb, refused before allocating.
    total += st.size;
    if (total > kMaxBytes || (st.comp_method == ZIP_CM_DEFLATE && st.size > st.comp_size * 1100 + 1024) ||
        (st.comp_method == ZIP_CM_STORE && st.size != st.comp_size))
      bad(source, "member '" + name + "' declares an implausible size");
    std::unique_ptr<zip_file_t, FileCloser> f(zip_fopen_index(z.get(), zip_uint64_t(i), 0));
    if (!f) bad(source, "member '" + name + "' cannot be opened (libzip: " + std::string(zip_strerror(z.get())) + ")");
    // A read error is a CRC mismatch or data that ends early; either refuses the archive.
    auto read_failed = [&](zip_int64_t n) {
      if (n < 0 && zip_error_code_zip(zip_file_get_error(f.get())) == ZIP_ER_CRC)
        bad(source, "member '" + name + "' fails its CRC check (the file is corrupted)");
      bad(source, "member '" + name + "' does not inflate to its declared size");
    };
    std::string data(size_t(st.size), '\0');
    zip_uint64_t got = 0;
    while (got < st.size) {
      const zip_int64_t n = zip_fread(f.get(), data.data() + got, st.size - got);
      if (n <= 0) read_failed(n);
      got += zip_uint64_t(n);
    }
    // libzip checks the CRC when the member's end is read: one more read reaches it.
    char extra;
    const zip_int64_t tail = zip_fread(f.get(), &extra, 1);
    if (tail != 0) read_failed(tail);
    if (name.size() > 4 && name.compare(name.size() - 4, 4, ".npy") == 0) name.resize(name.size() - 4);
    out[name] = std::move(data);
  }
  return out;
}

Members read(const std::string& path) { return parse(io::read_file(path), path); }

std::string format(const Members& members, bool compress) {
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* buffer = zip_source_buffer_create(nullptr, 0, 0, &err);
  if (!buffer) throw Error("npz: libzip: " + std::string(zip_error_strerror(&err)));
  // The archive writes into `buffer`; keep it past zip_close to read the bytes back.
  zip_source_keep(buffer);
  zip_t* z = zip_open_from_source(buffer, ZIP_TRUNCATE, &err);
  if (!z) {
    zip_source_free(buffer);
    throw Error("npz: libzip: " + std::string(zip_error_strerror(&err)));
  }
  zip_error_fini(&err);
  auto fail = [&](const std::string& what) {
    const std::string why = zip_strerror(z);
    zip_discard(z);
    zip_source_free(buffer);
    throw Error("npz: " + what + " (libzip: " + why + ")");
  };
  for (const auto& [key, bytes] : members) {
    zip_source_t* s = zip_source_buffer(z, bytes.data(), bytes.size(), 0);
    if (!s) fail("cannot add '" + key + "'");
    const zip_int64_t at = zip_file_add(z, (key + ".npy").c_str(), s, ZIP_FL_OVERWRITE | ZIP_FL_ENC_UTF_8);
    if (at < 0) {
      zip_source_free(s);
      fail("cannot add '" + key + "'");
    }
    if (zip_set_file_compression(z, zip_uint64_t(at), compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, compress ? 1 : 0) != 0)
      fail("cannot set the compression of '" + key + "'");
  }
  if (zip_close(z) != 0) fail("cannot write the archive");
  std::string out;
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_source_stat(buffer, &st) == 0 && zip_source_open(buffer) == 0) {
    out.resize(size_t(st.size));
    const zip_int64_t n = zip_source_read(buffer, out.data(), st.size);
    zip_source_close(buffer);
    if (n != zip_int64_t(st.size)) out.clear();
  }
  zip_source_free(buffer);
  if (out.empty() && !members.empty()) throw Error("npz: libzip wrote no archive");
  return out;
}

npy::Array numeric_member(const Members& f, const std::string& key, const std::string& source, const std::string& missing) {
  const auto it = f.find(key);
  if (it == f.end()) throw Error(source + ": " + missing);
  npy::Array a = npy::parse_numbers(it->second, source + ":" + key);
  npy::require_finite(a, source + ":" + key);
  return a;
}

}  // namespace nrmf::npz
