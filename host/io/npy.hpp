// NumPy .npy arrays (format 1.0/2.0, little-endian float32/float64, C order), DESIGN §4.
#pragma once

#include <string>
#include <vector>

namespace nrmf::npy {

struct Array {
  std::vector<long> shape;
  std::vector<double> data;  // C order, converted to double on read
  long size() const;
};

// Large arrays (a 256^3 scene SDF) read straight into their destination: the header alone, with
// every check read() makes (dtype, order, shape against the file's size), then the values as float.
struct Header {
  std::vector<long> shape;
  bool float64 = false;
  size_t data_start = 0, count = 0;
};
Header read_header(const std::string& path);
void read_values(const std::string& path, const Header& h, float* out);

// Anything but '<f4'/'<f8' C-order arrays is refused with a one-line reason naming the file.
Array read(const std::string& path);
Array parse(const std::string& bytes, const std::string& source);
// parse that also takes little-endian 32/64-bit integer arrays (a body model's faces and kinematic
// tree), converted to double: exact below 2^53.
Array parse_numbers(const std::string& bytes, const std::string& source);
std::string format(const Array& a, bool float64 = false);
// A 0-d unicode string array (dtype '<Un'), as AMASS stores `gender`.
std::string format_text(const std::string& ascii);
void write(const Array& a, const std::string& path, bool float64 = false);  // atomic

// Shape check helper: throws "SOURCE: expected shape (a,b,c), found (...)"; -1 matches any size.
void require_shape(const Array& a, const std::vector<long>& shape, const std::string& source);
std::string shape_string(const std::vector<long>& shape);

}  // namespace nrmf::npy

namespace nrmf::npy {
// Throws "SOURCE: value at [t,j,c] (frame t, joint j) is NaN" (or infinite) for non-finite values.
void require_finite(const Array& a, const std::string& source);
// "[i,j,k]" of a flat C-order index, with frame/joint names for joint arrays.
std::string index_string(const std::vector<long>& shape, size_t flat);
}  // namespace nrmf::npy
