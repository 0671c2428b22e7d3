// NumPy .npz archives (a ZIP of .npy members, stored or deflated), as AMASS and SMPL model files
// ship them. Sizes, offsets and CRCs are checked before anything is inflated (docs/robustness.md).
#pragma once

#include <map>
#include <string>

#include "host/io/npy.hpp"

namespace nrmf::npz {

// Member name without ".npy" -> the member's bytes (an .npy file, parse with npy::parse).
using Members = std::map<std::string, std::string>;

Members parse(const std::string& bytes, const std::string& source);
Members read(const std::string& path);

// Member `key` as a finite array of floats or integers (npy::parse_numbers), its errors naming
// "source:key"; a missing key throws "source: " + missing (what the file should have been).
npy::Array numeric_member(const Members& f, const std::string& key, const std::string& source, const std::string& missing);

// Stored (uncompressed) or deflated archive of the members, for tests and tools.
std::string format(const Members& members, bool compress);

}  // namespace nrmf::npz
