// Batch runs over folders and globs (host/cli/batch.hpp).
#include "host/cli/batch.hpp"

#include <glob.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "host/cli/progress.hpp"
#include "host/io/text_file.hpp"
#include "kernels/error.hpp"

namespace nrmf::cli {

namespace fs = std::filesystem;

bool is_batch_input(const std::string& in) {
  std::error_code ec;
  return fs::is_directory(in, ec) || in.find_first_of("*?[") != std::string::npos;
}

std::string stem_of(const std::string& path) { return fs::path(path).stem().string(); }

std::vector<std::string> expand_inputs(const std::string& in, const std::vector<std::string>& extensions) {
  auto wanted = [&](const fs::path& p) {
    return std::find(extensions.begin(), extensions.end(), p.extension().string()) != extensions.end();
  };
  std::vector<std::string> out;
  std::error_code ec;
  if (fs::is_directory(in, ec)) {
    for (const auto& e : fs::recursive_directory_iterator(in, ec))
      if (e.is_regular_file() && wanted(e.path())) out.push_back(e.path().string());
  } else {
    glob_t g{};
    if (::glob(in.c_str(), 0, nullptr, &g) == 0)
      for (size_t i = 0; i < g.gl_pathc; ++i)
        if (wanted(g.gl_pathv[i]) && fs::is_regular_file(g.gl_pathv[i], ec)) out.push_back(g.gl_pathv[i]);
    globfree(&g);
  }
  std::sort(out.begin(), out.end());
  std::string list;
  for (const auto& e : extensions) list += (list.empty() ? "" : ", ") + e;
  if (out.empty()) throw Error("no " + list + " files match '" + in + "'");
  return out;
}

void run_batch(const std::string& command, const std::string& in, const std::string& out_dir, const std::vector<std::string>& extensions,
               const std::string& out_ext, bool force, const CommonOptions& o,
               const std::function<void(const std::string&, const std::string&, const CommonOptions&)>& one) {
  const std::vector<std::string> inputs = expand_inputs(in, extensions);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir, ec))
    throw Error("with a folder or glob as --in, --out must be a folder; cannot create '" + out_dir + "'");
  nlohmann::json items = nlohmann::json::array();
  int written = 0, skipped = 0, failed = 0;
  std::vector<std::string> failures;
  Progress progress("nrmf " + command, int(inputs.size()), "files");
  for (size_t i = 0; i < inputs.size(); ++i) {
    const std::string out = out_dir + "/" + stem_of(inputs[i]) + out_ext;
    nlohmann::json item = {{"in", inputs[i]}, {"out", out}};
    if (!force && fs::exists(out, ec)) {
      item["status"] = "skipped (exists; --force redoes it)";
      ++skipped;
    } else {
      CommonOptions each = o;
      nlohmann::json metrics;
      each.metrics_out.clear();
      each.capture = &metrics;
      try {
        one(inputs[i], out, each);
        item["status"] = "written";
        item["metrics"] = metrics;
        ++written;
      } catch (const std::exception& e) {
        item["status"] = "failed";
        item["error"] = e.what();
        failures.push_back(inputs[i] + ": " + e.what());
        ++failed;
      }
    }
    items.push_back(item);
    progress.update(int(i + 1));
  }
  progress.finish();
  const nlohmann::json aggregate = {{"command", command}, {"inputs", items},  {"written", written},
                                    {"skipped", skipped}, {"failed", failed}, {"version", NRMF_VERSION}};
  io::write_file_atomic(o.metrics_out.empty() ? out_dir + "/metrics.json" : o.metrics_out, aggregate.dump(2) + "\n");
  std::fprintf(stderr, "nrmf %s: %zu inputs: %d written, %d skipped, %d failed\n", command.c_str(), inputs.size(), written, skipped,
               failed);
  for (const auto& f : failures) std::fprintf(stderr, "  failed: %s\n", f.c_str());
  if (failed) throw Error(std::to_string(failed) + " of " + std::to_string(inputs.size()) + " inputs failed (listed above)");
}

}  // namespace nrmf::cli
