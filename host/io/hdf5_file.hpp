// A thin RAII layer over the HDF5 C API: groups, n-d double/int datasets and string/number
// attributes, with errors as nrmf::Error naming the file and object (DESIGN §4).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace nrmf::h5 {

class File {
 public:
  static File create(const std::string& path);   // truncates
  static File open(const std::string& path);     // read-only
  static File open_rw(const std::string& path);  // read-write, for tools and tests that amend a file
  File(File&&) noexcept;
  File& operator=(File&&) = delete;
  ~File();

  void create_group(const std::string& name);
  bool exists(const std::string& name) const;
  void write(const std::string& name, const std::vector<double>& data, const std::vector<long>& shape);
  void write(const std::string& name, const std::vector<int64_t>& data, const std::vector<long>& shape);
  void write(const std::string& name, const std::vector<float>& data, const std::vector<long>& shape);
  // 16-bit integers, chunked along the first axis and deflated (byte shuffle first): for large
  // quantised data such as the model's motion library.
  void write_compressed(const std::string& name, const std::vector<int16_t>& data, const std::vector<long>& shape);
  std::vector<int16_t> read_shorts(const std::string& name, std::vector<long>* shape) const;
  std::vector<float> read_floats(const std::string& name, std::vector<long>* shape) const;
  std::vector<double> read_doubles(const std::string& name, std::vector<long>* shape) const;
  std::vector<int64_t> read_ints(const std::string& name, std::vector<long>* shape) const;
  // set_attr replaces an attribute of the same name.
  void set_attr(const std::string& object, const std::string& key, const std::string& value);
  void set_attr(const std::string& object, const std::string& key, double value);
  std::string attr_string(const std::string& object, const std::string& key) const;
  double attr_double(const std::string& object, const std::string& key) const;
  const std::string& path() const { return path_; }
  size_t size_bytes() const;  // the file's size on disk

 private:
  File(long long id, std::string path) : id_(id), path_(std::move(path)) {}
  long long id_;
  std::string path_;
};

}  // namespace nrmf::h5
