// NumPy arrays in and out of the Python module: float32/float64 checked with the CLI's
// words (npy::require_shape, require_finite), C-order views that copy only what is not C order.
#pragma once

#include <Eigen/Core>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "host/io/npy.hpp"

namespace nrmf::python {

namespace pyb = pybind11;

// A float32 or float64 input, C-contiguous (the caller's buffer when it already is).
struct ArrayIn {
  pyb::array array;
  std::vector<long> shape;
  bool f64 = false;
  std::string name;

  size_t size() const;
  double at(size_t i) const {
    return f64 ? static_cast<const double*>(array.data())[i] : double(static_cast<const float*>(array.data())[i]);
  }
};

// Anything that is not a real floating array (a list of floats becomes float64) is a ValueError
// "NAME: expected float32 or float64, found DTYPE".
ArrayIn array_in(pyb::handle obj, const std::string& name);
// `trailing` are the last dimensions (-1: any size); the leading ones may be any. Returns them.
std::vector<long> require_trailing(const ArrayIn& a, const std::vector<long>& trailing);
void require_shape(const ArrayIn& a, const std::vector<long>& shape);  // npy::require_shape's words
void require_finite(const ArrayIn& a);                                 // npy::require_finite's words

// The whole array as an npy::Array (the task inputs, which the CLI's checks then read).
npy::Array to_npy(const ArrayIn& a);
// An output array of this shape (float32 or float64) and its buffer.
template <typename T>
pyb::array_t<T> array_out(const std::vector<long>& shape) {
  std::vector<pyb::ssize_t> s(shape.begin(), shape.end());
  return pyb::array_t<T>(s);
}
pyb::array_t<double> vec3_out(const std::vector<Eigen::Vector3d>& v, std::vector<long> shape);

long product(const std::vector<long>& dims);
std::vector<long> concat(std::vector<long> a, const std::vector<long>& b);

}  // namespace nrmf::python
