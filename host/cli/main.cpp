// The `nrmf` executable: subcommand dispatch and the exit-code contract of DESIGN §4
// (0 success, 1 runtime/input error with one "nrmf: error: ..." line, 2 usage error).
#include <malloc.h>
#include <omp.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>

#include "host/cli/cli.hpp"
#include "host/cli/progress.hpp"
#include "host/io/text_file.hpp"
#include "kernels/error.hpp"
#include "kernels/parallel/cluster.hpp"
#include "kernels/parallel/thread_budget.hpp"

namespace nrmf::cli {

void add_common_options(CLI::App* cmd, CommonOptions& o) {
  cmd->add_option("--model", o.model, "Model file (default: the shipped model)");
  cmd->add_option("--backend", o.backend, "Compute backend (default: $NRMF_BACKEND, else auto)")
      ->check(CLI::IsMember({"auto", "cpu", "vulkan"}));
  cmd->add_flag("--quiet", o.quiet, "No progress and no backend notices on stderr (errors and the summary line stay)");
  cmd->add_option("--threads", o.threads, "CPU threads (0: all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", o.seed, "Random seed (generate: drawn from the clock and printed when not given)")
      ->each([&o](const std::string&) { o.seed_given = true; });
  cmd->add_option("--metrics-out", o.metrics_out, "Write timings and statistics as JSON");
  cmd->add_option("--vk-device", o.vk_device, "Vulkan device index or name (else $NRMF_VK_DEVICE)");
}

void add_map_option(CLI::App* cmd, std::string& map) {
  cmd->add_option("--map", map,
                  "Joint map MAP.json for a BVH of another skeleton (maps/mixamo.json, maps/cmu_amc2bvh.json, docs/import.md)");
}

void add_input_frame_options(CLI::App* cmd, InputFrameArgs& f) {
  cmd->add_option("--units", f.units, "Length unit of the input's joints or motion: m (default), cm, mm, in, ft")
      ->check(CLI::IsMember({"m", "cm", "mm", "in", "ft"}));
  cmd->add_option("--up", f.up, "Where the input's body points up: y (default), z (AMASS), x, -y, -z, -x; turned to +Y")
      ->check(CLI::IsMember({"y", "z", "x", "-y", "-z", "-x"}));
}

void apply_common_options(const CommonOptions& o) {
  if (o.backend != "auto" && o.backend != "cpu" && o.backend != "vulkan")
    throw Error("NRMF_BACKEND must be auto, cpu or vulkan, found '" + o.backend + "'");
  Progress::silence(o.quiet);
  parallel::request_threads(o.threads);
  parallel::adapt_threads();
  if (!o.metrics_out.empty()) require_output("--metrics-out", o.metrics_out, ".json");
}

void write_metrics(const CommonOptions& o, nlohmann::json metrics) {
  if (o.capture) {
    *o.capture = std::move(metrics);
    return;
  }
  if (o.metrics_out.empty()) return;
  metrics["version"] = NRMF_VERSION;
  metrics["seed"] = o.seed;
  metrics["threads"] = omp_get_max_threads();
  if (const double busy = parallel::busy_elsewhere(); busy >= 0) metrics["cpu_busy_elsewhere_cores"] = busy;
  io::write_file_atomic(o.metrics_out, metrics.dump(2) + "\n");
}

std::string default_data_dir() {
  const char* env = std::getenv("NRMF_DATA");
  return env && *env ? env : NRMF_DEFAULT_DATA;
}

std::string shipped_model_path() { return std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5"; }

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& ch : e) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  return e;
}

void require_output(const std::string& flag, const std::string& path, const std::vector<std::string>& exts) {
  require_output_dir(path);
  const std::string e = lower_extension(path);
  static const char* const kKnown[] = {".bvh", ".npy", ".npz", ".h5", ".hdf5", ".csv", ".json", ".html", ".svg", ".obj"};
  const bool known = std::find(std::begin(kKnown), std::end(kKnown), e) != std::end(kKnown);
  const bool wanted =
      std::find(exts.begin(), exts.end(), e) != exts.end() || (e == ".hdf5" && std::find(exts.begin(), exts.end(), ".h5") != exts.end());
  if (known && !wanted) {
    std::string names;
    for (size_t i = 0; i < exts.size(); ++i) names += (i ? " or " : "") + exts[i].substr(1);
    throw CLI::ValidationError(flag, path + " names a " + e.substr(1) + " file, but this command writes " + names + " there");
  }
}

void require_output(const std::string& flag, const std::string& path, const std::string& ext) {
  require_output(flag, path, std::vector<std::string>{ext});
}

void require_output_dir(const std::string& path) {
  const auto dir = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec)) throw Error("output directory '" + dir.string() + "' does not exist");
}

}  // namespace nrmf::cli

int main(int argc, char** argv) {
  using namespace nrmf::cli;
  nrmf::io::remove_temporaries_on_signals();
  // Under mpirun or srun the ranks share batch runs (batch.cpp); otherwise this does nothing.
  nrmf::parallel::start_cluster(&argc, &argv);
  // mpirun stops the other ranks with SIGTERM when one dies; each survivor says so once.
  if (nrmf::parallel::cluster_size() > 1) {
    std::string line = "nrmf: error: rank ";
    line += std::to_string(nrmf::parallel::cluster_rank());
    line += " of ";
    line += std::to_string(nrmf::parallel::cluster_size());
    line += " stopped: another rank of this job failed or the job was cancelled (nothing half-written is left)\n";
    nrmf::io::set_signal_line(line);
  }
  // Once main returns the rank has done its part: a SIGTERM from mpirun to a rank still exiting
  // (another rank returned 1 first) is cleanup, not news, so the line goes quiet before
  // MPI_Finalize, which may wait on the other ranks long enough for that signal to land.
  struct StopCluster {
    ~StopCluster() {
      nrmf::io::set_signal_line("");
      nrmf::parallel::stop_cluster();
    }
  } stop_cluster;
  // The tasks allocate and free megabytes of per-iteration buffers on long clips; glibc would hand
  // them back to the kernel each time (mmap above its threshold, heap trimming) and fault them in
  // again zeroed, which made denoise on 3000 frames 1.8x slower than linear. Freed memory stays.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  CLI::App app{"nrmf: Neural Riemannian Motion Fields (human motion prior)", "nrmf"};
  app.set_version_flag("--version", NRMF_VERSION);
  app.require_subcommand(1);
  CommonOptions common;
  if (const char* b = std::getenv("NRMF_BACKEND"); b && *b) common.backend = b;
  common.command_line = "nrmf";
  for (int i = 1; i < argc; ++i) common.command_line += std::string(" ") + argv[i];
  register_info(app, common);
  register_convert(app, common);
  register_dataset(app, common);
  register_demo(app, common);
  register_check(app, common);
  register_train(app, common);
  register_score(app, common);
  register_project(app, common);
  register_denoise(app, common);
  register_inbetween(app, common);
  register_generate(app, common);
  register_fit2d(app, common);
  register_view(app, common);
  register_bench(app, common);
  register_benchmark(app, common);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::RequiredError& e) {
    // CLI11 names the first missing option only; a user fixing a command line wants them all.
    std::string missing;
    for (const CLI::App* sub : app.get_subcommands())
      for (const CLI::Option* opt : sub->get_options())
        if (opt->get_required() && opt->count() == 0) missing += (missing.empty() ? "" : ", ") + opt->get_name();
    if (missing.empty()) {
      app.exit(e);
    } else {
      std::fprintf(stderr, "%s %s: missing %s\nRun with --help for more information.\n", "nrmf",
                   app.get_subcommands().front()->get_name().c_str(), missing.c_str());
    }
    return 2;
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const FailedElsewhere&) {
    return 1;
  } catch (const nrmf::Error& e) {
    std::fprintf(stderr, "nrmf: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "nrmf: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
