// NumPy array checks and conversions of the Python module (arrays.hpp).
#include "python/src/arrays.hpp"

#include <cmath>

namespace nrmf::python {

size_t ArrayIn::size() const { return size_t(product(shape)); }

long product(const std::vector<long>& dims) {
  long n = 1;
  for (const long d : dims) n *= d;
  return n;
}

std::vector<long> concat(std::vector<long> a, const std::vector<long>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

ArrayIn array_in(pyb::handle obj, const std::string& name) {
  if (obj.is_none()) throw pyb::value_error(name + ": expected an array, found None");
  pyb::array a = pyb::array::ensure(obj);
  if (!a) throw pyb::value_error(name + ": expected a float32 or float64 array");
  const char kind = a.dtype().kind();
  const int bytes = int(a.dtype().itemsize());
  if (kind != 'f' || (bytes != 4 && bytes != 8))
    throw pyb::value_error(name + ": expected float32 or float64, found " + std::string(pyb::str(a.dtype())));
  ArrayIn in;
  in.f64 = bytes == 8;
  in.name = name;
  // The caller's buffer when it is C-contiguous and native-endian; else one C-order copy.
  if (in.f64)
    in.array = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>::ensure(a);
  else
    in.array = pyb::array_t<float, pyb::array::c_style | pyb::array::forcecast>::ensure(a);
  for (pyb::ssize_t d = 0; d < in.array.ndim(); ++d) in.shape.push_back(long(in.array.shape(d)));
  return in;
}

std::vector<long> require_trailing(const ArrayIn& a, const std::vector<long>& trailing) {
  const size_t n = trailing.size();
  bool ok = a.shape.size() >= n;
  for (size_t i = 0; ok && i < n; ++i) ok = trailing[i] < 0 || a.shape[a.shape.size() - n + i] == trailing[i];
  if (!ok)
    throw pyb::value_error(a.name + ": expected shape (...," + npy::shape_string(trailing).substr(1) + ", found " +
                           npy::shape_string(a.shape));
  return std::vector<long>(a.shape.begin(), a.shape.end() - long(n));
}

void require_shape(const ArrayIn& a, const std::vector<long>& shape) {
  bool ok = a.shape.size() == shape.size();
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || shape[i] == a.shape[i];
  if (!ok) throw pyb::value_error(a.name + ": expected shape " + npy::shape_string(shape) + ", found " + npy::shape_string(a.shape));
}

void require_finite(const ArrayIn& a) {
  const size_t n = a.size();
  for (size_t i = 0; i < n; ++i) {
    const double v = a.at(i);
    if (!std::isfinite(v))
      throw pyb::value_error(a.name + ": value at " + npy::index_string(a.shape, i) + " is " + (std::isnan(v) ? "NaN" : "infinite"));
  }
}

npy::Array to_npy(const ArrayIn& a) {
  npy::Array out;
  out.shape = a.shape;
  out.data.resize(a.size());
  for (size_t i = 0; i < out.data.size(); ++i) out.data[i] = a.at(i);
  return out;
}

pyb::array_t<double> vec3_out(const std::vector<Eigen::Vector3d>& v, std::vector<long> shape) {
  auto out = array_out<double>(shape);
  double* p = out.mutable_data();
  for (size_t i = 0; i < v.size(); ++i)
    for (int c = 0; c < 3; ++c) p[3 * i + c] = v[i][c];
  return out;
}

}  // namespace nrmf::python
