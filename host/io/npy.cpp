// NPY reader and writer: a strict header parser, so a garbage header fails with a clear reason.
#include "host/io/npy.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <charconv>

#include "host/io/text_file.hpp"
#include "kernels/error.hpp"

namespace nrmf::npy {

long Array::size() const {
  long n = 1;
  for (long s : shape) n *= s;
  return n;
}

std::string shape_string(const std::vector<long>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ',';
    s += (shape[i] < 0 ? std::string("*") : std::to_string(shape[i]));
  }
  return s + ")";
}

void require_shape(const Array& a, const std::vector<long>& shape, const std::string& source) {
  bool ok = a.shape.size() == shape.size();
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || shape[i] == a.shape[i];
  if (!ok) throw Error(source + ": expected shape " + shape_string(shape) + ", found " + shape_string(a.shape));
}

namespace {

[[noreturn]] void bad(const std::string& source, const std::string& why) { throw Error(source + ": not a supported .npy file: " + why); }

// A plain scan rather than std::regex: libstdc++'s regex recurses per character and overflows the
// stack on long hostile headers.
std::string dict_value(const std::string& header, const std::string& key, const std::string& source) {
  for (const char q : {'\'', '"'}) {
    const size_t k = header.find(q + key + q);
    if (k == std::string::npos) continue;
    size_t p = k + key.size() + 2;
    while (p < header.size() && header[p] == ' ') ++p;
    if (p >= header.size() || header[p] != ':') break;
    ++p;
    while (p < header.size() && header[p] == ' ') ++p;
    if (p >= header.size()) break;
    const char c = header[p];
    const char close = c == '(' ? ')' : (c == '\'' || c == '"') ? c : 0;
    if (close) {
      const size_t e = header.find(close, p + 1);
      if (e == std::string::npos) break;
      return header.substr(p, e - p + 1);
    }
    for (const char* word : {"True", "False"})
      if (header.compare(p, std::strlen(word), word) == 0) return word;
    break;
  }
  bad(source, "header has no readable '" + key + "'");
}

}  // namespace

namespace {

// What the header says and where the data starts, checked against the bytes there.
struct Layout {
  std::vector<long> shape;
  int width = 0;
  char kind = 'f';  // 'f' float, 'i' signed, 'u' unsigned integer
  size_t n = 0, data_start = 0;
};

// b holds at least the header; the file is file_size bytes long.
Layout layout(const std::string& b, size_t file_size, const std::string& source, bool integers = false) {
  if (b.size() < 10 || std::memcmp(b.data(), "\x93NUMPY", 6) != 0) bad(source, "missing the \\x93NUMPY magic");
  const int major = static_cast<unsigned char>(b[6]);
  size_t header_len = 0, start = 0;
  if (major == 1) {
    header_len = size_t(static_cast<unsigned char>(b[8])) | size_t(static_cast<unsigned char>(b[9])) << 8;
    start = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) bad(source, "truncated header");
    for (int i = 0; i < 4; ++i) header_len |= size_t(static_cast<unsigned char>(b[8 + i])) << (8 * i);
    start = 12;
    if (major == 3) bad(source, "format version 3.0 (utf-8 headers) is not supported");
  } else {
    bad(source, "format version " + std::to_string(major) + " is not supported (1.0 or 2.0)");
  }
  if (start + header_len > b.size()) bad(source, "truncated header");
  if (header_len > (1u << 20)) bad(source, "header longer than 1 MiB");
  const std::string header = b.substr(start, header_len);
  const std::string descr = dict_value(header, "descr", source);
  const std::string fortran = dict_value(header, "fortran_order", source);
  const std::string shape_s = dict_value(header, "shape", source);
  int width = 0;
  char kind = 'f';
  const std::string type = descr.size() == 5 ? descr.substr(1, 3) : "";
  if (type == "<f4" || type == "<f8")
    width = type[2] - '0';
  else if (integers && (type == "<i4" || type == "<i8" || type == "<u4" || type == "<u8"))
    width = type[2] - '0', kind = type[1];
  else
    bad(source,
        "dtype " + descr +
            (integers ? " (only little-endian 32- or 64-bit integers or floats)" : " (only little-endian float32 '<f4' or float64 '<f8')"));
  if (fortran != "False") bad(source, "Fortran-ordered arrays are not supported (save with C order)");
  Layout a;
  a.width = width;
  a.kind = kind;
  const std::string inner = shape_s.substr(1, shape_s.size() - 2);
  // The tuple is digits, commas and spaces only; each size is bounded and so is their product,
  // so a header claiming an absurd shape is refused before anything is allocated.
  size_t n = 1;
  for (size_t p = 0; p < inner.size();) {
    while (p < inner.size() && inner[p] == ' ') ++p;
    if (p == inner.size()) break;
    long v = 0;
    const auto r = std::from_chars(inner.data() + p, inner.data() + inner.size(), v);
    if (r.ec != std::errc() || v < 0) bad(source, "cannot read shape " + shape_s);
    a.shape.push_back(v);
    if (a.shape.size() > 8) bad(source, "more than 8 dimensions");
    if (__builtin_mul_overflow(n, size_t(v), &n)) bad(source, "shape " + shape_s + " is too large");
    p = size_t(r.ptr - inner.data());
    while (p < inner.size() && inner[p] == ' ') ++p;
    if (p < inner.size() && inner[p] != ',') bad(source, "cannot read shape " + shape_s);
    ++p;
  }
  const size_t data_start = start + header_len;
  size_t bytes = 0;
  const bool overflow = __builtin_mul_overflow(n, size_t(width), &bytes);
  if (overflow || file_size - data_start != bytes)
    bad(source, "data holds " + std::to_string(file_size - data_start) + " bytes, shape " + shape_string(a.shape) + " needs " +
                    (overflow ? std::string("more") : std::to_string(bytes)) + " (truncated?)");
  a.n = n;
  a.data_start = data_start;
  return a;
}

template <typename T>
std::vector<T> values(const std::string& b, const Layout& l) {
  std::vector<T> out(l.n);
  const char* p = b.data() + l.data_start;
  if (l.n == 0) return out;  // out.data() may be null, which memcpy must not be given
  if (l.kind != 'f') {
    for (size_t i = 0; i < l.n; ++i) {
      uint64_t u = 0;
      std::memcpy(&u, p + size_t(l.width) * i, size_t(l.width));
      if (l.kind == 'i' && l.width == 4)
        out[i] = T(int32_t(uint32_t(u)));
      else if (l.kind == 'i')
        out[i] = T(int64_t(u));
      else
        out[i] = T(u);
    }
  } else if (l.width == sizeof(T)) {
    std::memcpy(out.data(), p, l.n * sizeof(T));
  } else if (l.width == 4) {
    for (size_t i = 0; i < l.n; ++i) {
      float f;
      std::memcpy(&f, p + 4 * i, 4);
      out[i] = T(f);
    }
  } else {
    for (size_t i = 0; i < l.n; ++i) {
      double d;
      std::memcpy(&d, p + 8 * i, 8);
      out[i] = T(d);
    }
  }
  return out;
}

}  // namespace

Array parse(const std::string& b, const std::string& source) {
  const Layout l = layout(b, b.size(), source);
  return {l.shape, values<double>(b, l)};
}

Array parse_numbers(const std::string& b, const std::string& source) {
  const Layout l = layout(b, b.size(), source, true);
  return {l.shape, values<double>(b, l)};
}

Header read_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read '" + path + "': " + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const size_t size = size_t(in.tellg());
  in.seekg(0, std::ios::beg);
  // The header's length is in its first 12 bytes; it is at most 1 MiB (layout refuses more).
  std::string head(std::min<size_t>(size, 12), '\0');
  in.read(head.data(), long(head.size()));
  size_t len = 0;
  if (head.size() >= 10 && head[6] == 1)
    len = size_t(static_cast<unsigned char>(head[8])) | size_t(static_cast<unsigned char>(head[9])) << 8;
  if (head.size() >= 12 && head[6] == 2)
    for (int i = 0; i < 4; ++i) len |= size_t(static_cast<unsigned char>(head[8 + i])) << (8 * i);
  const size_t want = std::min(size, 12 + std::min<size_t>(len, 1u << 20));
  head.resize(want);
  in.seekg(0, std::ios::beg);
  in.read(head.data(), long(want));
  const Layout l = layout(head, size, path);
  return {l.shape, l.width == 8, l.data_start, l.n};
}

void read_values(const std::string& path, const Header& h, float* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read '" + path + "': " + std::strerror(errno));
  in.seekg(long(h.data_start));
  if (h.count == 0) return;
  if (!h.float64) {
    in.read(reinterpret_cast<char*>(out), long(h.count * 4));
  } else {
    std::vector<double> chunk(1 << 16);
    for (size_t done = 0; done < h.count && in;) {
      const size_t n = std::min(chunk.size(), h.count - done);
      in.read(reinterpret_cast<char*>(chunk.data()), long(n * 8));
      for (size_t i = 0; i < n; ++i) out[done + i] = float(chunk[i]);
      done += n;
    }
  }
  if (!in) throw Error("cannot read '" + path + "': the file ended early");
}

Array read(const std::string& path) { return parse(io::read_file(path), path); }

namespace {

std::string npy_header(const std::string& dict) {
  std::string header = dict;
  // Pad with spaces so the data starts on a 64-byte boundary, newline last (format 1.0).
  const size_t total = 10 + header.size() + 1;
  header += std::string((64 - total % 64) % 64, ' ') + "\n";
  if (header.size() > 65535) throw Error("npy header too long");
  std::string out = "\x93NUMPY";
  out += char(1);
  out += char(0);
  out += char(header.size() & 0xff);
  out += char(header.size() >> 8);
  return out + header;
}

}  // namespace

std::string format_text(const std::string& ascii) {
  std::string out =
      npy_header("{'descr': '<U" + std::to_string(std::max<size_t>(1, ascii.size())) + "', 'fortran_order': False, 'shape': (), }");
  for (char c : ascii) out += std::string{c, '\0', '\0', '\0'};  // UTF-32LE of ASCII
  if (ascii.empty()) out += std::string(4, '\0');
  return out;
}

std::string format(const Array& a, bool float64) {
  // A NaN that reached an output is a bug or a diverged optimisation: say where, write nothing.
  require_finite(a, "refusing to write an output");
  std::string shape = "(";
  for (size_t i = 0; i < a.shape.size(); ++i)
    shape += std::to_string(a.shape[i]) + (a.shape.size() == 1 || i + 1 < a.shape.size() ? "," : "");
  shape += ")";
  std::string out =
      npy_header(std::string("{'descr': '") + (float64 ? "<f8" : "<f4") + "', 'fortran_order': False, 'shape': " + shape + ", }");
  const size_t n = a.data.size();
  const size_t w = float64 ? 8 : 4;
  const size_t off = out.size();
  out.resize(off + n * w);
  for (size_t i = 0; i < n; ++i) {
    if (float64) {
      std::memcpy(&out[off + 8 * i], &a.data[i], 8);
    } else {
      const float f = float(a.data[i]);
      std::memcpy(&out[off + 4 * i], &f, 4);
    }
  }
  return out;
}

void write(const Array& a, const std::string& path, bool float64) {
  if (long(a.data.size()) != a.size()) throw Error("npy write: data size does not match shape " + shape_string(a.shape));

  io::write_file_atomic(path, format(a, float64));
}

}  // namespace nrmf::npy

namespace nrmf::npy {

std::string index_string(const std::vector<long>& shape, size_t flat) {
  std::vector<long> idx(shape.size());
  for (size_t d = shape.size(); d-- > 0;) {
    idx[d] = shape[d] ? long(flat % size_t(shape[d])) : 0;
    flat = shape[d] ? flat / size_t(shape[d]) : 0;
  }
  std::string s = "[";
  for (size_t d = 0; d < idx.size(); ++d) {
    if (d) s += ',';
    s += std::to_string(idx[d]);
  }
  s += "]";
  // Joint arrays are (T, J, C) or (K, T, J, C): name the frame and joint a user looks for.
  if (idx.size() == 3) s += " (frame " + std::to_string(idx[0]) + ", joint " + std::to_string(idx[1]) + ")";
  if (idx.size() == 4)
    s += " (motion " + std::to_string(idx[0]) + ", frame " + std::to_string(idx[1]) + ", joint " + std::to_string(idx[2]) + ")";
  return s;
}

void require_finite(const Array& a, const std::string& source) {
  for (size_t i = 0; i < a.data.size(); ++i)
    if (!std::isfinite(a.data[i]))
      throw Error(source + ": value at " + index_string(a.shape, i) + " is " + (std::isnan(a.data[i]) ? "NaN" : "infinite"));
}

}  // namespace nrmf::npy
