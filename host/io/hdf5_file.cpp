// HDF5 C API wrapper; automatic error printing is silenced so failures surface as one line.
#include "host/io/hdf5_file.hpp"

#include <hdf5.h>
#include <zlib.h>

#include <algorithm>
#include <memory>

#include "kernels/error.hpp"

namespace nrmf::h5 {

namespace {

void quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Handle() {
    if (id >= 0) close(id);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
};

std::vector<hsize_t> dims(const std::vector<long>& shape) { return {shape.begin(), shape.end()}; }

template <typename T>
void write_impl(hid_t file, const std::string& path, const std::string& name, const std::vector<T>& data, const std::vector<long>& shape,
                hid_t type, hid_t create = H5P_DEFAULT) {
  long n = 1;
  for (long s : shape) n *= s;
  if (n != long(data.size())) throw Error(path + ": dataset '" + name + "' size does not match its shape");
  const auto d = dims(shape);
  Handle space(H5Screate_simple(int(d.size()), d.data(), nullptr), H5Sclose);
  Handle set(H5Dcreate2(file, name.c_str(), type, space.id, H5P_DEFAULT, create, H5P_DEFAULT), H5Dclose);
  if (set.id < 0) throw Error(path + ": cannot create dataset '" + name + "'");
  if (!data.empty() && H5Dwrite(set.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0)
    throw Error(path + ": cannot write dataset '" + name + "'");
}

// direct: a faster reader for the layouts it knows, tried before H5Dread (false: not one of them).
template <typename T>
std::vector<T> read_impl(hid_t file, const std::string& path, const std::string& name, std::vector<long>* shape, hid_t type,
                         size_t ratio = 1, bool (*direct)(hid_t, const std::vector<hsize_t>&, T*) = nullptr) {
  Handle set(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (set.id < 0) throw Error(path + ": missing dataset '" + name + "'");
  Handle space(H5Dget_space(set.id), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.id);
  if (rank < 0 || rank > 8) throw Error(path + ": cannot read the shape of '" + name + "'");
  std::vector<hsize_t> d(static_cast<size_t>(rank));
  H5Sget_simple_extent_dims(space.id, d.data(), nullptr);
  // Refuse a shape the file cannot hold before allocating for it (nrmf writes uncompressed data,
  // but for the datasets it deflates, which it reads with the ratio they may reach).
  size_t n = 1;
  for (auto x : d)
    if (__builtin_mul_overflow(n, size_t(x), &n)) throw Error(path + ": dataset '" + name + "' claims an absurd shape");
  hsize_t file_size = 0;
  H5Fget_filesize(file, &file_size);
  if (n > ratio * size_t(file_size) + (1u << 20) || n > (size_t(1) << 31))
    throw Error(path + ": dataset '" + name + "' claims " + std::to_string(n) + " elements, more than the file holds");
  std::vector<T> out(n);
  if (n > 0 && !(direct && direct(set.id, d, out.data())) && H5Dread(set.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw Error(path + ": cannot read dataset '" + name + "'");
  if (shape) shape->assign(d.begin(), d.end());
  return out;
}

}  // namespace

File File::create(const std::string& path) {
  quiet();
  // The 1.8 object format at least: it keeps attributes over 64 KB in dense storage (a target
  // cache key or a provenance that lists thousands of data files), where the 1.0 format's
  // compact attributes cannot hold them.
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (fapl.id < 0 || H5Pset_libver_bounds(fapl.id, H5F_LIBVER_V18, H5F_LIBVER_LATEST) < 0)
    throw Error("cannot create HDF5 file '" + path + "': file access properties");
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.id);
  if (id < 0) throw Error("cannot create HDF5 file '" + path + "'");
  return File(id, path);
}

namespace {

long long open_existing(const std::string& path, unsigned flags) {
  quiet();
  if (H5Fis_hdf5(path.c_str()) <= 0) throw Error("'" + path + "' is not a readable HDF5 file");
  const hid_t id = H5Fopen(path.c_str(), flags, H5P_DEFAULT);
  if (id < 0) throw Error("cannot open HDF5 file '" + path + "'" + (flags == H5F_ACC_RDWR ? " for writing" : ""));
  return id;
}

// set_attr replaces: an attribute of the same name goes first.
void remove_attr(hid_t file, const std::string& object, const std::string& key) {
  if (H5Aexists_by_name(file, object.c_str(), key.c_str(), H5P_DEFAULT) > 0)
    H5Adelete_by_name(file, object.c_str(), key.c_str(), H5P_DEFAULT);
}

}  // namespace

File File::open(const std::string& path) { return File(open_existing(path, H5F_ACC_RDONLY), path); }
File File::open_rw(const std::string& path) { return File(open_existing(path, H5F_ACC_RDWR), path); }

File::File(File&& o) noexcept : id_(o.id_), path_(std::move(o.path_)) { o.id_ = -1; }
File::~File() {
  if (id_ >= 0) H5Fclose(hid_t(id_));
}

void File::create_group(const std::string& name) {
  Handle g(H5Gcreate2(hid_t(id_), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (g.id < 0) throw Error(path_ + ": cannot create group '" + name + "'");
}

size_t File::size_bytes() const {
  hsize_t n = 0;
  H5Fget_filesize(hid_t(id_), &n);
  return size_t(n);
}

bool File::exists(const std::string& name) const { return H5Lexists(hid_t(id_), name.c_str(), H5P_DEFAULT) > 0; }

void File::write(const std::string& name, const std::vector<double>& data, const std::vector<long>& shape) {
  write_impl(hid_t(id_), path_, name, data, shape, H5T_NATIVE_DOUBLE);
}
void File::write(const std::string& name, const std::vector<int64_t>& data, const std::vector<long>& shape) {
  write_impl(hid_t(id_), path_, name, data, shape, H5T_NATIVE_INT64);
}
void File::write(const std::string& name, const std::vector<float>& data, const std::vector<long>& shape) {
  write_impl(hid_t(id_), path_, name, data, shape, H5T_NATIVE_FLOAT);
}
void File::write_compressed(const std::string& name, const std::vector<int16_t>& data, const std::vector<long>& shape) {
  if (shape.empty() || shape[0] < 1) throw Error(path_ + ": compressed dataset '" + name + "' needs at least one row");
  auto chunk = dims(shape);
  chunk[0] = std::min<hsize_t>(chunk[0], 4096);
  Handle create(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (create.id < 0 || H5Pset_chunk(create.id, int(chunk.size()), chunk.data()) < 0 || H5Pset_shuffle(create.id) < 0 ||
      H5Pset_deflate(create.id, 6) < 0)
    throw Error(path_ + ": cannot set up compression for dataset '" + name + "'");
  write_impl(hid_t(id_), path_, name, data, shape, H5T_NATIVE_INT16, create.id);
}
namespace {

// write_compressed's datasets read chunk by chunk, the chunks inflated and unshuffled on every
// core (HDF5's own filter pipeline runs on one): false where the dataset is any other layout, and
// the caller then reads it through HDF5.
bool read_deflated_chunks(hid_t set, const std::vector<hsize_t>& d, int16_t* out) {
  Handle type(H5Dget_type(set), H5Tclose);
  if (type.id < 0 || H5Tequal(type.id, H5T_NATIVE_INT16) <= 0) return false;
  Handle create(H5Dget_create_plist(set), H5Pclose);
  if (create.id < 0 || H5Pget_layout(create.id) != H5D_CHUNKED || H5Pget_nfilters(create.id) != 2) return false;
  const H5Z_filter_t order[2] = {H5Z_FILTER_SHUFFLE, H5Z_FILTER_DEFLATE};
  for (unsigned i = 0; i < 2; ++i) {
    unsigned flags = 0, config = 0;
    size_t n = 8;
    unsigned values[8];
    char filter_name[32];
    if (H5Pget_filter2(create.id, i, &flags, &n, values, sizeof filter_name, filter_name, &config) != order[i]) return false;
  }
  std::vector<hsize_t> chunk(d.size());
  if (H5Pget_chunk(create.id, int(d.size()), chunk.data()) != int(d.size())) return false;
  for (size_t k = 1; k < d.size(); ++k)
    if (chunk[k] != d[k]) return false;
  const size_t row = [&] {
    size_t r = 1;
    for (size_t k = 1; k < d.size(); ++k) r *= size_t(d[k]);
    return r;
  }();
  const size_t chunk_rows = size_t(chunk[0]), chunks = (size_t(d[0]) + chunk_rows - 1) / chunk_rows;
  // The stored chunks one after another (left uninitialised: every byte is read into).
  std::vector<size_t> at(chunks + 1, 0);
  std::vector<hsize_t> offset(d.size(), 0);
  for (size_t c = 0; c < chunks; ++c) {
    offset[0] = hsize_t(c * chunk_rows);
    hsize_t bytes = 0;
    if (H5Dget_chunk_storage_size(set, offset.data(), &bytes) < 0 || bytes == 0) return false;
    at[c + 1] = at[c] + size_t(bytes);
  }
  const std::unique_ptr<unsigned char[]> raw(new unsigned char[at[chunks]]);
  for (size_t c = 0; c < chunks; ++c) {
    offset[0] = hsize_t(c * chunk_rows);
    uint32_t skipped = 0;
    if (H5Dread_chunk(set, H5P_DEFAULT, offset.data(), &skipped, raw.get() + at[c]) < 0 || skipped != 0) return false;
  }
  bool ok = true;
#pragma omp parallel
  {
    // Every chunk holds chunk_rows rows, the last one padded past the dataset's end.
    const size_t n = chunk_rows * row;
    const std::unique_ptr<unsigned char[]> shuffled(new unsigned char[n * 2]);
#pragma omp for schedule(dynamic)
    for (size_t c = 0; c < chunks; ++c) {
      const size_t rows = std::min(chunk_rows, size_t(d[0]) - c * chunk_rows);
      uLongf size = uLongf(n * 2);
      if (uncompress(shuffled.get(), &size, raw.get() + at[c], uLong(at[c + 1] - at[c])) != Z_OK || size != n * 2) {
#pragma omp atomic write
        ok = false;
        continue;
      }
      unsigned char* to = reinterpret_cast<unsigned char*>(out + c * chunk_rows * row);
      for (size_t i = 0; i < rows * row; ++i) to[2 * i] = shuffled[i], to[2 * i + 1] = shuffled[n + i];
    }
  }
  return ok;
}

}  // namespace

std::vector<int16_t> File::read_shorts(const std::string& name, std::vector<long>* shape) const {
  // Deflate reaches about 1000:1 at most.
  return read_impl<int16_t>(hid_t(id_), path_, name, shape, H5T_NATIVE_INT16, 1024, read_deflated_chunks);
}
std::vector<float> File::read_floats(const std::string& name, std::vector<long>* shape) const {
  return read_impl<float>(hid_t(id_), path_, name, shape, H5T_NATIVE_FLOAT);
}
std::vector<double> File::read_doubles(const std::string& name, std::vector<long>* shape) const {
  return read_impl<double>(hid_t(id_), path_, name, shape, H5T_NATIVE_DOUBLE);
}
std::vector<int64_t> File::read_ints(const std::string& name, std::vector<long>* shape) const {
  return read_impl<int64_t>(hid_t(id_), path_, name, shape, H5T_NATIVE_INT64);
}

void File::set_attr(const std::string& object, const std::string& key, const std::string& value) {
  remove_attr(hid_t(id_), object, key);
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.id, value.empty() ? 1 : value.size());
  H5Tset_strpad(type.id, H5T_STR_NULLTERM);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate_by_name(hid_t(id_), object.c_str(), key.c_str(), type.id, space.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (a.id < 0 || H5Awrite(a.id, type.id, value.empty() ? "" : value.c_str()) < 0)
    throw Error(path_ + ": cannot write attribute '" + key + "' of '" + object + "'");
}

void File::set_attr(const std::string& object, const std::string& key, double value) {
  remove_attr(hid_t(id_), object, key);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate_by_name(hid_t(id_), object.c_str(), key.c_str(), H5T_NATIVE_DOUBLE, space.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  if (a.id < 0 || H5Awrite(a.id, H5T_NATIVE_DOUBLE, &value) < 0)
    throw Error(path_ + ": cannot write attribute '" + key + "' of '" + object + "'");
}

namespace {

// An attribute nrmf reads holds one value: anything else would overrun the read buffer.
void require_scalar(hid_t a, const std::string& path, const std::string& key) {
  Handle space(H5Aget_space(a), H5Sclose);
  if (space.id < 0 || H5Sget_simple_extent_npoints(space.id) != 1) throw Error(path + ": attribute '" + key + "' is not a single value");
}

}  // namespace

std::string File::attr_string(const std::string& object, const std::string& key) const {
  Handle a(H5Aopen_by_name(hid_t(id_), object.c_str(), key.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (a.id < 0) throw Error(path_ + ": missing attribute '" + key + "' of '" + object + "'");
  require_scalar(a.id, path_, key);
  Handle type(H5Aget_type(a.id), H5Tclose);
  if (H5Tget_class(type.id) != H5T_STRING) throw Error(path_ + ": attribute '" + key + "' is not a string");
  if (H5Tis_variable_str(type.id) > 0) {
    // h5py writes variable-length strings by default.
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.id, H5T_VARIABLE);
    char* buf = nullptr;
    if (H5Aread(a.id, mem.id, &buf) < 0 || !buf) throw Error(path_ + ": cannot read attribute '" + key + "'");
    std::string s(buf);
    H5free_memory(buf);
    return s;
  }
  const size_t n = H5Tget_size(type.id);
  if (n == 0 || n > (size_t(16) << 20)) throw Error(path_ + ": attribute '" + key + "' has an absurd length");
  std::string s(n, '\0');
  if (H5Aread(a.id, type.id, s.data()) < 0) throw Error(path_ + ": cannot read attribute '" + key + "'");
  s.resize(s.find('\0') == std::string::npos ? n : s.find('\0'));
  return s;
}

double File::attr_double(const std::string& object, const std::string& key) const {
  Handle a(H5Aopen_by_name(hid_t(id_), object.c_str(), key.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (a.id < 0) throw Error(path_ + ": missing attribute '" + key + "' of '" + object + "'");
  require_scalar(a.id, path_, key);
  Handle type(H5Aget_type(a.id), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.id);
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) throw Error(path_ + ": attribute '" + key + "' is not a number");
  double v = 0;
  if (H5Aread(a.id, H5T_NATIVE_DOUBLE, &v) < 0) throw Error(path_ + ": cannot read attribute '" + key + "'");
  return v;
}

}  // namespace nrmf::h5
