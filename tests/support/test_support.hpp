// Helpers shared by the host tests: the data directory (skipping visibly when it is absent) and
// scratch directories.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace nrmf::test {

inline std::string data_dir() {
  const char* env = std::getenv("NRMF_DATA");
  return env && *env ? env : NRMF_TEST_DATA;
}

// Absolute path of a data file, or empty when the data is not present.
inline std::string data_file(const std::string& rel) {
  const std::string p = data_dir() + "/" + rel;
  return std::filesystem::exists(p) ? p : "";
}

inline std::filesystem::path scratch(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("nrmf_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace nrmf::test

// Data-dependent tests skip with a message when ../shared/data (or $NRMF_DATA) is missing; in CI
// (CI set) a missing data directory is a failure.
#define NRMF_REQUIRE_DATA(path)                                                           \
  do {                                                                                    \
    if ((path).empty()) {                                                                 \
      if (std::getenv("CI")) FAIL() << "data not found under " << nrmf::test::data_dir(); \
      GTEST_SKIP() << "data not found under " << nrmf::test::data_dir();                  \
    }                                                                                     \
  } while (0)
