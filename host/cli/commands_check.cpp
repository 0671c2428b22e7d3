// `nrmf check --in FILE`: reads a BVH, NPY or HDF5 file the way every command does and prints
// what it holds, so a user learns in one line whether (and why not) a file is usable.
#include <cstdio>
#include <filesystem>

#include "host/cli/cli.hpp"
#include "host/dataset/dataset.hpp"
#include "host/import/import.hpp"
#include "host/io/npy.hpp"
#include "kernels/error.hpp"

namespace nrmf::cli {

void register_check(CLI::App& app, CommonOptions& o) {
  auto in = std::make_shared<std::string>();
  auto map = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand("check", "Validate a .bvh, .npy or .h5 input and summarise it");
  c->add_option("--in", *in, "File to check")->required();
  add_map_option(c, *map);
  add_common_options(c, o);
  c->callback([in, map, &o] {
    apply_common_options(o);
    const std::string ext = std::filesystem::path(*in).extension().string();
    nlohmann::json m = {{"command", "check"}, {"file", *in}};
    if (ext == ".bvh") {
      const Imported im = import_file(*in, false, "", *map);
      std::printf("%s: BVH, %s skeleton, %d frames at %.4g fps -> %d canonical frames at 30 fps\n", in->c_str(), im.report.profile.c_str(),
                  im.report.source_frames, im.report.source_fps, im.report.frames);
      m["import"] = im.report.to_json();
    } else if (ext == ".npy") {
      const npy::Array a = npy::read(*in);
      npy::require_finite(a, *in);
      std::printf("%s: NPY array of shape %s, all values finite\n", in->c_str(), npy::shape_string(a.shape).c_str());
      m["shape"] = a.shape;
    } else if (ext == ".h5" || ext == ".hdf5") {
      const StateSet s = load_states(*in, "train");
      std::printf("%s: nrmf data set, %ld training states\n", in->c_str(), s.rows);
      m["train_states"] = s.rows;
    } else {
      throw Error(*in + ": unknown file type '" + ext + "' (expected .bvh, .npy or .h5)");
    }
    write_metrics(o, m);
  });
}

}  // namespace nrmf::cli
