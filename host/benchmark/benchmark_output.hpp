// What every `nrmf benchmark` shares (docs/benchmarks.md): its files (OUT/summary.md,
// OUT/metrics.csv, OUT/windows.csv per-clip rows, OUT/config.json with the provenance that repeats
// the run), the --windows cap dealt over clips and the --ablations rows.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <utility>
#include <vector>

#include "host/tto/prior.hpp"

namespace nrmf::benchmark {

// The source checkout's commit (with "-dirty" when it has changes) or "unknown" outside one, the
// model file and its CRC-32.
nlohmann::json provenance(const std::string& model_path);

struct BenchmarkFiles {
  std::string summary_md, metrics_csv, windows_csv;
};
// --windows N: of groups holding counts[g] windows each, which to take so that at most `cap`
// (0: all) are taken, dealt round-robin (every group's k-th before any group's k+1-th).
std::vector<std::vector<bool>> deal_round_robin(const std::vector<size_t>& counts, int cap);

// --ablations: per prior of `base`, base without it ("NRMF without P") and it alone ("P alone").
std::vector<std::pair<std::string, tto::Priors>> prior_ablations(const tto::Priors& base);

// Writes the four files into out_dir (created), each atomically.
void write_benchmark(const std::string& out_dir, const BenchmarkFiles& files, const nlohmann::json& config);

}  // namespace nrmf::benchmark
