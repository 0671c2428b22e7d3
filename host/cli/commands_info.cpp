// `nrmf info`: version, backends, devices and the model this build would use (DESIGN §4).
#include <omp.h>

#include <cstdio>
#include <filesystem>

#include "host/cli/cli.hpp"

namespace nrmf::cli {

void register_info(CLI::App& app, CommonOptions& o) {
  CLI::App* c = app.add_subcommand("info", "Show backends, devices, the model and the data directory");
  add_common_options(c, o);
  c->callback([&o] {
    apply_common_options(o);
    const std::string model = o.model.empty() ? shipped_model_path() : o.model;
    const std::string data = default_data_dir();
    std::error_code ec;
    std::printf("nrmf %s\n", NRMF_VERSION);
    std::printf("backends:\n  cpu     available (OpenMP, %d threads)\n  vulkan  not built in this version\n", omp_get_max_threads());
    std::printf("model: %s (%s)\n", model.c_str(), std::filesystem::exists(model, ec) ? "present" : "not found: no fields trained yet");
    std::printf("data:  %s (%s)\n", data.c_str(), std::filesystem::is_directory(data, ec) ? "present" : "not found");
    std::printf("conventions: metres, seconds, radians; Y up; 30 fps; quaternions (w,x,y,z), w >= 0; right perturbations\n");
    write_metrics(o, {{"command", "info"}, {"model", model}, {"data", data}});
  });
}

}  // namespace nrmf::cli
