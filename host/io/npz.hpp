// NumPy .npz archives (a ZIP of .npy members, stored or deflated), as AMASS and SMPL model files
// ship them. Sizes, offsets and CRCs are checked before anything is inflated (docs/robustness.md).
#pragma once

#include <map>
#include <string>

namespace nrmf::npz {

// Member name without ".npy" -> the member's bytes (an .npy file, parse with npy::parse).
using Members = std::map<std::string, std::string>;

Members parse(const std::string& bytes, const std::string& source);
Members read(const std::string& path);

// Stored (uncompressed) or deflated archive of the members, for tests and tools.
std::string format(const Members& members, bool compress);

}  // namespace nrmf::npz
