// `nrmf info`: version, backends, devices and the model this build would use (DESIGN §4).
#include <omp.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "host/cli/cli.hpp"
#include "host/model/model.hpp"
#include "kernels/mlp/evaluator_dispatch.hpp"
#include "kernels/vulkan/context.hpp"
#include "kernels/error.hpp"
#include "kernels/parallel/cluster.hpp"

namespace nrmf::cli {

namespace {

// "N motion files", "empty: ..." or "not found": a folder that exists but holds nothing to train on
// is not "present" to a user.
std::string data_dir_state(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return "not found";
  long bvh = 0, npz = 0;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, std::filesystem::directory_options::skip_permission_denied, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    const std::string e = it->path().extension().string();
    bvh += e == ".bvh" || e == ".BVH";
    npz += e == ".npz";
  }
  if (bvh + npz == 0) return "empty: no .bvh or .npz files";
  std::string s = std::to_string(bvh) + " BVH file" + (bvh == 1 ? "" : "s");
  if (npz > 0) s += ", " + std::to_string(npz) + " npz file" + (npz == 1 ? "" : "s");
  return s;
}

}  // namespace

void register_info(CLI::App& app, CommonOptions& o) {
  CLI::App* c = app.add_subcommand("info", "Show backends, devices, the model and the data directory");
  add_common_options(c, o);
  c->callback([&o] {
    apply_common_options(o);
    const std::string model = o.model.empty() ? shipped_model_path() : o.model;
    const std::string data = default_data_dir();
    std::error_code ec;
    std::printf("nrmf %s\n", NRMF_VERSION);
    std::printf("backends:\n  cpu     available (OpenMP, %d threads%s; field kernel: %s)\n", omp_get_max_threads(),
                o.threads > 0 || std::getenv("OMP_NUM_THREADS") ? "" : ", fewer while other processes keep cores busy",
                mlp::tiled_kernel_isa());
    nlohmann::json devices = nlohmann::json::array();
    try {
      const auto devs = vk::list_devices();
      std::printf("  vulkan  %zu device%s\n", devs.size(), devs.size() == 1 ? "" : "s");
      for (const auto& d : devs) {
        std::printf("    [%d] %s (%s), driver %s, Vulkan %s\n", d.index, d.name.c_str(), d.type.c_str(), d.driver.c_str(),
                    d.api_string().c_str());
        devices.push_back({{"index", d.index}, {"name", d.name}, {"type", d.type}, {"driver", d.driver}, {"api", d.api_string()}});
      }
    } catch (const Error& e) {
      std::printf("  vulkan  unavailable (%s)\n", e.what());
    }
    if (parallel::mpi_built())
      std::printf("mpi:   built in (%s); this run: %d rank%s%s\n", parallel::mpi_library().c_str(), parallel::cluster_size(),
                  parallel::cluster_size() == 1 ? "" : "s", parallel::cluster_size() == 1 ? " (start with mpirun -n N for more)" : "");
    else
      std::printf("mpi:   not built in (install libopenmpi-dev and rebuild for mpirun batch runs)\n");
    nlohmann::json model_info = {{"path", model}};
    if (std::filesystem::exists(model, ec)) {
      // A broken model is reported, not fatal: info is what a user runs to find out what is wrong.
      try {
        const Model m = load_model(model);
        std::printf("model: %s\n", model.c_str());
        for (int k = 0; k < 3; ++k) {
          const auto& f = m.field(FieldKind(k));
          const auto& p = m.provenance["fields"][field_name(FieldKind(k))];
          std::printf("  %-12s %zu parameters, %d x %d inputs, trained %d steps, final L1 %.5f\n", field_name(FieldKind(k)),
                      f.param_count(), f.spec.joints, f.spec.in_dim, p.value("steps", 0), p.value("final_l1", 0.0));
          model_info[field_name(FieldKind(k))] = f.param_count();
        }
        std::printf("  trained by: %s (git %s)\n", m.provenance.value("command", "?").c_str(),
                    m.provenance.value("git_revision", "?").c_str());
        const char* prior = m.rotation_prior.empty()   ? "none (denoise and fit2d leave the unseen rotations where IK puts them)"
                            : m.rotation_prior.joint() ? "21 joints, with their correlations"
                                                       : "21 joints, independent";
        std::printf("  rotation prior: %s\n", prior);
        model_info["rotation_prior"] = m.rotation_prior.empty() ? "none" : m.rotation_prior.joint() ? "joint" : "independent";
        // Read here, though in-betweening alone needs it: info is where a broken library should show.
        long library_frames = 0;
        if (!m.motion_library) {
          std::printf("  motion library: none (in-betweening runs on the fields alone)\n");
        } else {
          try {
            library_frames = m.motion_library->total_frames();
            std::printf("  motion library: %d clips, %ld frames (in-betweening's motion matching)\n", m.motion_library->clips(),
                        library_frames);
          } catch (const Error& e) {
            std::printf("  motion library: unusable (%s)\n", e.what());
          }
        }
        model_info["motion_library_frames"] = library_frames;
      } catch (const Error& e) {
        std::printf("model: %s (unusable: %s)\n", model.c_str(), e.what());
      }
    } else {
      std::printf("model: %s (not found; train one with nrmf train --out %s)\n", model.c_str(), model.c_str());
    }
    std::printf("data:  %s (%s)\n", data.c_str(), data_dir_state(data).c_str());
    std::printf("conventions: metres, seconds, radians; Y up; 30 fps; quaternions (w,x,y,z), w >= 0; right perturbations\n");
    write_metrics(o, {{"command", "info"},
                      {"cpu_kernel", mlp::tiled_kernel_isa()},
                      {"model", model_info},
                      {"data", data},
                      {"vulkan_devices", devices},
                      {"mpi", {{"built", parallel::mpi_built()}, {"ranks", parallel::cluster_size()}}}});
  });
}

}  // namespace nrmf::cli
