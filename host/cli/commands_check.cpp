// `nrmf check --in FILE`: reads a BVH, NPY or HDF5 file the way every command does and prints
// what it holds, so a user learns in one line whether (and why not) a file is usable.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "host/cli/cli.hpp"
#include "host/cli/task_io.hpp"
#include "host/dataset/dataset.hpp"
#include "host/import/import.hpp"
#include "host/io/npy.hpp"
#include "kernels/error.hpp"

namespace nrmf::cli {

namespace {

// What an array is to nrmf and which commands read it; throws when none does.
std::string npy_use(const npy::Array& a, const std::string& path, const InputFrameArgs& frame) {
  const auto& s = a.shape;
  const long J = kCanonicalJoints;
  if (s.size() == 3 && s[1] == J && s[2] == 3) {
    // (u, v, confidence) keypoints have pixel coordinates beside confidences in [0, 1].
    bool confidences = true;
    double pixels = 0;
    for (size_t i = 0; i < a.data.size(); i += 3) {
      confidences = confidences && a.data[i + 2] >= 0 && a.data[i + 2] <= 1;
      pixels = std::max({pixels, std::abs(a.data[i]), std::abs(a.data[i + 1])});
    }
    if (confidences && pixels > 10) return std::to_string(s[0]) + " frames of 2-D keypoints (u, v, confidence): fit2d --keypoints";
    const std::vector<Eigen::Vector3d> joints = read_joints(path, -1, frame);
    char h[64];
    std::snprintf(h, sizeof h, "%.2f", body_height(joints, int(s[0])));
    return std::to_string(s[0]) + " frames of joints (body " + h + " m tall): denoise --in, fit2d --init, view";
  }
  if (s.size() == 4 && s[2] == J && s[3] == 3)
    return std::to_string(s[0]) + " motions of " + std::to_string(s[1]) + " frames (generate's output): view";
  if (s.size() == 2 && s[1] == J) {
    for (double w : a.data)
      if (w < 0 || w > 1)
        throw Error(path + ": a (T, 22) array is a visibility mask, whose weights must lie in [0, 1]; found " + std::to_string(w));
    return std::to_string(s[0]) + " frames of visibility weights: denoise --visibility";
  }
  throw Error(path + ": no nrmf command reads an array of shape " + npy::shape_string(s) +
              " (joints (T, 22, 3), keypoints (T, 22, 3), visibility (T, 22), generated motions (K, T, 22, 3))");
}

}  // namespace

void register_check(CLI::App& app, CommonOptions& o) {
  auto in = std::make_shared<std::string>();
  auto map = std::make_shared<std::string>();
  auto frame = std::make_shared<InputFrameArgs>();
  CLI::App* c = app.add_subcommand("check", "Validate a .bvh, .npy or .h5 input and summarise it");
  c->add_option("--in", *in, "File to check")->required();
  add_map_option(c, *map);
  add_input_frame_options(c, *frame);
  add_common_options(c, o);
  c->callback([in, map, frame, &o] {
    apply_common_options(o);
    const std::string ext = std::filesystem::path(*in).extension().string();
    nlohmann::json m = {{"command", "check"}, {"file", *in}};
    if (ext == ".bvh") {
      const Imported im = read_rig(*in, *map, *frame).imported;
      std::printf("%s: BVH, %s skeleton, %d frames at %.4g fps -> %d canonical frames at 30 fps\n", in->c_str(), im.report.profile.c_str(),
                  im.report.source_frames, im.report.source_fps, im.report.frames);
      m["import"] = im.report.to_json();
    } else if (ext == ".npy") {
      const npy::Array a = npy::read(*in);
      npy::require_finite(a, *in);
      const std::string use = npy_use(a, *in, *frame);
      std::printf("%s: NPY array of shape %s, all values finite: %s\n", in->c_str(), npy::shape_string(a.shape).c_str(), use.c_str());
      m["shape"] = a.shape;
      m["use"] = use;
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
