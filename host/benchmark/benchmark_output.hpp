// What every `nrmf benchmark` writes (docs/benchmarks.md): OUT/summary.md, OUT/metrics.csv,
// OUT/windows.csv (per-clip rows) and OUT/config.json with the provenance that repeats the run.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>

namespace nrmf::benchmark {

// The source checkout's commit (with "-dirty" when it has changes) or "unknown" outside one, the
// model file and its CRC-32.
nlohmann::json provenance(const std::string& model_path);

struct BenchmarkFiles {
  std::string summary_md, metrics_csv, windows_csv;
};
// Writes the four files into out_dir (created), each atomically.
void write_benchmark(const std::string& out_dir, const BenchmarkFiles& files, const nlohmann::json& config);

}  // namespace nrmf::benchmark
