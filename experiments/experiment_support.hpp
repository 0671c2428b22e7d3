// What every experiment program shares: where the data is and where its results go.
#pragma once

#include <cstdlib>
#include <string>

namespace nrmf::experiments {

// argv[index] when given, else $NRMF_DATA, else the build-time default beside the repository.
inline std::string data_dir_arg(int argc, char** argv, int index) {
  if (argc > index) return argv[index];
  const char* env = std::getenv("NRMF_DATA");
  return env && *env ? env : NRMF_DEFAULT_DATA;
}

inline std::string arg_or(int argc, char** argv, int index, const std::string& fallback) {
  return argc > index ? argv[index] : fallback;
}

}  // namespace nrmf::experiments
