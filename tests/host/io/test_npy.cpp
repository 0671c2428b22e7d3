// NPY reader/writer: float32/float64 round trips, format 2.0, and clear refusals of everything
// else (big-endian, integer dtypes, Fortran order, bad magic, truncated data, garbage headers).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "host/io/npy.hpp"
#include "kernels/error.hpp"

using namespace nrmf;

namespace {

std::string make_npy(int major, const std::string& header, size_t data_bytes) {
  std::string h = header;
  const size_t pre = major == 1 ? 10 : 12;
  h += std::string((64 - (pre + h.size() + 1) % 64) % 64, ' ') + "\n";
  std::string out = "\x93NUMPY";
  out += char(major);
  out += char(0);
  if (major == 1) {
    out += char(h.size() & 0xff);
    out += char(h.size() >> 8);
  } else {
    for (int i = 0; i < 4; ++i) out += char((h.size() >> (8 * i)) & 0xff);
  }
  return out + h + std::string(data_bytes, '\0');
}

void expect_refused(const std::string& bytes, const std::string& fragment) {
  try {
    npy::parse(bytes, "in.npy");
    ADD_FAILURE() << "accepted, expected: " << fragment;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("in.npy"), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Npy, RoundTripsFloat32AndFloat64) {
  npy::Array a;
  a.shape = {2, 3, 4};
  for (int i = 0; i < 24; ++i) a.data.push_back(0.1 * i - 1.0);
  for (bool f64 : {false, true}) {
    const std::string bytes = npy::format(a, f64);
    // Data starts on a 64-byte boundary, as NumPy writes it.
    const size_t header_len = size_t(static_cast<unsigned char>(bytes[8])) | size_t(static_cast<unsigned char>(bytes[9])) << 8;
    EXPECT_EQ((10 + header_len) % 64, 0u);
    const npy::Array b = npy::parse(bytes, "x.npy");
    EXPECT_EQ(b.shape, a.shape);
    for (int i = 0; i < 24; ++i) EXPECT_NEAR(b.data[i], a.data[i], f64 ? 0.0 : 1e-7);
  }
}

TEST(Npy, ReadsFormat2AndScalarsAndOneDimensional) {
  std::string b = make_npy(2, "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }", 24);
  const double v[3] = {1.5, -2.0, 3.25};
  std::memcpy(&b[b.size() - 24], v, 24);
  const npy::Array a = npy::parse(b, "v2.npy");
  ASSERT_EQ(a.shape, std::vector<long>{3});
  EXPECT_EQ(a.data[2], 3.25);
  const npy::Array s = npy::parse(make_npy(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (), }", 4), "s.npy");
  EXPECT_TRUE(s.shape.empty());
  EXPECT_EQ(s.size(), 1);
}

TEST(Npy, RefusesUnsupportedFiles) {
  expect_refused("garbage", "magic");
  expect_refused(make_npy(1, "{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }", 8), "'>f4'");
  expect_refused(make_npy(1, "{'descr': '<i4', 'fortran_order': False, 'shape': (2,), }", 8), "'<i4'");
  expect_refused(make_npy(1, "{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }", 8), "Fortran");
  expect_refused(make_npy(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (2,3), }", 20), "truncated");
  expect_refused(make_npy(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (2,x), }", 8), "shape");
  expect_refused(make_npy(1, "{'fortran_order': False, 'shape': (2,), }", 8), "'descr'");
  expect_refused(make_npy(3, "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }", 8), "3.0");
  std::string cut = make_npy(1, "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }", 8);
  expect_refused(cut.substr(0, 20), "truncated header");
}

TEST(Npy, ShapeAndFiniteChecks) {
  npy::Array a;
  a.shape = {5, 22, 3};
  a.data.assign(5 * 22 * 3, 0.0);
  EXPECT_NO_THROW(npy::require_shape(a, {-1, 22, 3}, "j.npy"));
  EXPECT_THROW(npy::require_shape(a, {-1, 21, 3}, "j.npy"), Error);
  a.data[17] = std::nan("");
  EXPECT_THROW(npy::require_finite(a, "j.npy"), Error);
}

TEST(Npy, WritersRefuseNonFiniteValuesAndSayWhere) {
  npy::Array a{{4, 22, 3}, std::vector<double>(4 * 22 * 3, 0.5)};
  EXPECT_NO_THROW(npy::format(a));
  a.data[2 * 66 + 7 * 3 + 2] = std::nan("");
  try {
    npy::format(a);
    ADD_FAILURE() << "a NaN was formatted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("[2,7,2] (frame 2, joint 7) is NaN"), std::string::npos) << e.what();
  }
}

TEST(Npy, HostileShapesAreRefusedBeforeAllocating) {
  // A claimed 10^12-element array in a few bytes, and a shape whose product overflows 64 bits.
  expect_refused(make_npy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000, 1000000), }", 8), "needs 8000000000000");
  expect_refused(make_npy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296, 4), }", 8), "too large");
  expect_refused(make_npy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (1,1,1,1,1,1,1,1,1), }", 8), "8 dimensions");
  expect_refused(make_npy(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (-3,), }", 8), "shape");
}
