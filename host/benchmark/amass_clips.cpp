// AMASS folders, splits and clips (amass_clips.hpp).
#include "host/benchmark/amass_clips.hpp"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "host/io/npy.hpp"
#include "host/io/npz.hpp"
#include "kernels/error.hpp"

namespace nrmf::benchmark {

namespace fs = std::filesystem;

std::vector<std::string> amass_split(const std::string& split) {
  if (split == "test") return {"Transitions_mocap", "SSM_synced"};
  if (split == "humor") return {"Transitions_mocap", "HumanEva"};
  std::vector<std::string> out;
  std::stringstream s(split);
  for (std::string item; std::getline(s, item, ',');)
    if (!item.empty()) out.push_back(item);
  if (out.empty()) throw Error("--split must be test, humor or a comma list of AMASS sub-dataset folders");
  return out;
}

namespace {

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// The releases' motion files; shape and model files (`*_stagei.npz`, `shape.npz`, `model.npz`)
// end otherwise.
bool is_motion_file(const std::string& file) {
  return ends_with(file, "_poses.npz") || ends_with(file, "_stageii.npz") || ends_with(file, "_fps.npz");
}

}  // namespace

std::vector<AmassFile> find_amass_files(const std::string& root, const std::vector<std::string>& datasets) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw Error("--amass " + root + ": not a folder");
  std::vector<AmassFile> out;
  std::vector<std::string> missing;
  for (const std::string& d : datasets) {
    const fs::path dir = fs::path(root) / d;
    if (!fs::is_directory(dir, ec)) {
      missing.push_back(d);
      continue;
    }
    for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
      if (it->is_regular_file(ec) && is_motion_file(it->path().filename().string())) {
        const std::string rel = fs::relative(it->path(), root, ec).string();
        out.push_back({it->path().string(), d, rel.substr(0, rel.size() - 4)});
      }
  }
  if (out.empty()) {
    std::string list;
    for (const std::string& d : datasets) list += (list.empty() ? "" : ", ") + d;
    throw Error("--amass " + root + ": no motion files (*_poses.npz, *_stageii.npz, *_fps.npz) in " + list +
                (missing.size() == datasets.size() ? " (none of those folders is there)" : ""));
  }
  std::sort(out.begin(), out.end(), [](const AmassFile& a, const AmassFile& b) { return a.path < b.path; });
  return out;
}

AmassClip read_amass_clip(const AmassFile& file, const AmassBody& body) {
  AmassClip c;
  c.file = file;
  const npz::Members f = npz::read(file.path);
  c.motion = amass_motion(f, body, file.path, &c.source);
  if (f.count("betas")) c.betas = npy::parse_numbers(f.at("betas"), file.path + ":betas").data;
  return c;
}

}  // namespace nrmf::benchmark
