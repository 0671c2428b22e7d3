// Shared pieces of the `nrmf` command (DESIGN §4): common flags, metrics output, registration.
#pragma once

#include <CLI/CLI.hpp>
#include <exception>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace nrmf {
struct Model;
}

namespace nrmf::cli {

struct CommonOptions {
  std::string model;             // default: the shipped model
  std::string backend = "auto";  // else $NRMF_BACKEND
  int threads = 0;               // 0: OpenMP's default
  uint64_t seed = 0;
  bool seed_given = false;   // --seed was on the command line
  bool quiet = false;        // --quiet: no progress, no backend notices
  std::string command_line;  // the run's arguments, for reports
  std::string metrics_out;
  std::string vk_device;              // --vk-device INDEX|NAME (else NRMF_VK_DEVICE)
  nlohmann::json* capture = nullptr;  // batch runs collect each file's metrics here instead
};

// A rank of an MPI batch run whose failures rank 0 reports: the process exits 1 without a line of
// its own.
struct FailedElsewhere : std::exception {
  const char* what() const noexcept override { return "failed (reported by rank 0)"; }
};

// Adds --model, --backend, --threads, --seed, --metrics-out to a subcommand.
void add_common_options(CLI::App* cmd, CommonOptions& o);
// Applies --threads; throws on a backend this build cannot serve.
void apply_common_options(const CommonOptions& o);
// Writes `metrics` (plus version, seed, threads) atomically when --metrics-out was given.
void write_metrics(const CommonOptions& o, nlohmann::json metrics);
// The data directory: NRMF_DATA, else the build-time default beside the repository.
std::string default_data_dir();
std::string shipped_model_path();
// --model, else the shipped model; a missing file says how to train one.
Model load_model_option(const CommonOptions& o);
// The directory part of `path` must exist, so a bad output path fails before any work is done.
void require_output_dir(const std::string& path);
// require_output_dir, and a usage error (exit 2) when the name's extension is another format
// nrmf knows than the `ext` the command writes there (--out x.npy on a command that writes BVH).
void require_output(const std::string& flag, const std::string& path, const std::string& ext);
// The same with several formats the command can write there (chosen by the extension).
void require_output(const std::string& flag, const std::string& path, const std::vector<std::string>& exts);
// The extension of `path`, lower case, with its dot ("" for none).
std::string lower_extension(const std::string& path);
// --map MAP.json on a subcommand that reads BVH.
void add_map_option(CLI::App* cmd, std::string& map);
// --units and --up on a subcommand that reads joints or motion (host/motion/input_frame.hpp).
struct InputFrameArgs {
  std::string units, up;
};
void add_input_frame_options(CLI::App* cmd, InputFrameArgs& f);

void register_info(CLI::App& app, CommonOptions& o);
void register_convert(CLI::App& app, CommonOptions& o);
void register_dataset(CLI::App& app, CommonOptions& o);
void register_demo(CLI::App& app, CommonOptions& o);
void register_check(CLI::App& app, CommonOptions& o);
void register_train(CLI::App& app, CommonOptions& o);
void register_score(CLI::App& app, CommonOptions& o);
void register_project(CLI::App& app, CommonOptions& o);
void register_denoise(CLI::App& app, CommonOptions& o);
void register_inbetween(CLI::App& app, CommonOptions& o);
void register_generate(CLI::App& app, CommonOptions& o);
void register_fit2d(CLI::App& app, CommonOptions& o);
void register_view(CLI::App& app, CommonOptions& o);
void register_bench(CLI::App& app, CommonOptions& o);
void register_benchmark(CLI::App& app, CommonOptions& o);

}  // namespace nrmf::cli
