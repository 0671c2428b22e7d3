// Benchmark outputs and their provenance (benchmark_output.hpp).
#include "host/benchmark/benchmark_output.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "host/io/checksum.hpp"
#include "host/io/text_file.hpp"
#include "kernels/error.hpp"

namespace nrmf::benchmark {

namespace {

std::string run_git(const std::string& args) {
  const std::string cmd = "git -C '" + std::string(NRMF_SOURCE_DIR) + "' " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "";
  std::string out;
  std::array<char, 256> buf{};
  while (fgets(buf.data(), int(buf.size()), p)) out += buf.data();
  pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

}  // namespace

nlohmann::json provenance(const std::string& model_path) {
  std::string sha = run_git("rev-parse HEAD");
  if (sha.size() != 40)
    sha = "unknown";
  else if (!run_git("status --porcelain --untracked-files=no").empty())
    sha += "-dirty";
  const std::string bytes = io::read_file(model_path);
  const uint32_t crc = io::crc32_update(0, bytes.data(), bytes.size());
  char hex[16];
  std::snprintf(hex, sizeof hex, "%08lx", static_cast<unsigned long>(crc));
  return {{"git_sha", sha}, {"nrmf_version", NRMF_VERSION}, {"model", model_path}, {"model_crc32", hex}, {"model_bytes", bytes.size()}};
}

void write_benchmark(const std::string& out_dir, const BenchmarkFiles& files, const nlohmann::json& config) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (!std::filesystem::is_directory(out_dir, ec)) throw Error("--out " + out_dir + ": cannot create the folder");
  io::write_file_atomic(out_dir + "/summary.md", files.summary_md);
  io::write_file_atomic(out_dir + "/metrics.csv", files.metrics_csv);
  io::write_file_atomic(out_dir + "/windows.csv", files.windows_csv);
  io::write_file_atomic(out_dir + "/config.json", config.dump(2) + "\n");
}

std::vector<std::vector<bool>> deal_round_robin(const std::vector<size_t>& counts, int cap) {
  size_t total = 0;
  for (size_t n : counts) total += n;
  const size_t want = cap > 0 ? std::min(total, size_t(cap)) : total;
  std::vector<std::vector<bool>> take(counts.size());
  for (size_t g = 0; g < counts.size(); ++g) take[g].assign(counts[g], false);
  size_t taken = 0;
  for (size_t k = 0; taken < want; ++k)
    for (size_t g = 0; g < counts.size() && taken < want; ++g)
      if (k < counts[g]) take[g][k] = true, ++taken;
  return take;
}

std::vector<std::pair<std::string, tto::Priors>> prior_ablations(const tto::Priors& base) {
  std::vector<std::pair<std::string, tto::Priors>> runs;
  for (const auto& entry : tto::prior_registry()) {
    if (!base.has(entry.name)) continue;
    runs.push_back({"NRMF without " + std::string(entry.name), base.without(entry.name)});
    runs.push_back({std::string(entry.name) + " alone", tto::Priors::none().with(entry.name)});
  }
  return runs;
}

}  // namespace nrmf::benchmark
