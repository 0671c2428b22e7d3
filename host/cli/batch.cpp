// Batch runs over folders and globs (host/cli/batch.hpp).
#include "host/cli/batch.hpp"

#include <glob.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "host/cli/progress.hpp"
#include "host/io/text_file.hpp"
#include "kernels/error.hpp"
#include "kernels/parallel/cluster.hpp"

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
  // Under mpirun the ranks take the inputs one at a time from a counter on rank 0, so a long clip
  // holds back only its own rank; each writes its outputs, rank 0 the aggregate.
  const int rank = parallel::cluster_rank(), ranks = parallel::cluster_size();
  nlohmann::json mine = nlohmann::json::array();
  int written = 0, skipped = 0, failed = 0;
  std::optional<Progress> progress;
  if (ranks == 1) progress.emplace("nrmf " + command, int(inputs.size()), "files");
  {
    parallel::SharedCounter counter;
    int done = 0;
    for (long i; (i = counter.next()) < long(inputs.size());) {
      const std::string& input = inputs[size_t(i)];
      const std::string out = out_dir + "/" + stem_of(input) + (out_ext.empty() ? lower_extension(input) : out_ext);
      nlohmann::json item = {{"index", i}, {"in", input}, {"out", out}, {"rank", rank}};
      const auto t0 = std::chrono::steady_clock::now();
      if (!force && fs::exists(out, ec)) {
        item["status"] = "skipped (exists; --force redoes it)";
        ++skipped;
      } else {
        CommonOptions each = o;
        nlohmann::json metrics;
        each.metrics_out.clear();
        each.capture = &metrics;
        try {
          one(input, out, each);
          item["status"] = "written";
          item["metrics"] = metrics;
          ++written;
        } catch (const std::exception& e) {
          item["status"] = "failed";
          item["error"] = e.what();
          ++failed;
        }
      }
      item["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      mine.push_back(item);
      if (progress) progress->update(++done);
    }
  }
  if (progress) progress->finish();
  const std::vector<std::string> from_ranks = parallel::gather_to_root(mine.dump());
  const long failed_anywhere = parallel::sum_over_ranks(failed);
  if (rank != 0) {
    if (failed_anywhere) throw FailedElsewhere();
    return;
  }
  std::vector<nlohmann::json> items(inputs.size());
  written = skipped = failed = 0;
  std::vector<std::string> failures;
  for (const std::string& text : from_ranks)
    for (nlohmann::json& item : nlohmann::json::parse(text)) {
      const size_t i = item["index"].get<size_t>();
      item.erase("index");
      const std::string status = item["status"];
      written += status == "written", skipped += status.rfind("skipped", 0) == 0, failed += status == "failed";
      if (status == "failed") failures.push_back(item["in"].get<std::string>() + ": " + item["error"].get<std::string>());
      items[i] = std::move(item);
    }
  const nlohmann::json aggregate = {{"command", command}, {"inputs", items}, {"written", written},     {"skipped", skipped},
                                    {"failed", failed},   {"ranks", ranks},  {"version", NRMF_VERSION}};
  io::write_file_atomic(o.metrics_out.empty() ? out_dir + "/metrics.json" : o.metrics_out, aggregate.dump(2) + "\n");
  const std::string on = ranks > 1 ? " (" + std::to_string(ranks) + " ranks)" : "";
  std::fprintf(stderr, "nrmf %s: %zu inputs: %d written, %d skipped, %d failed%s\n", command.c_str(), inputs.size(), written, skipped,
               failed, on.c_str());
  for (const auto& f : failures) std::fprintf(stderr, "  failed: %s\n", f.c_str());
  if (failed) throw Error(std::to_string(failed) + " of " + std::to_string(inputs.size()) + " inputs failed (listed above)");
}

}  // namespace nrmf::cli
