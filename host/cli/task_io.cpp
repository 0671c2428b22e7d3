// Shared readers and writers of the task commands.
#include "host/cli/task_io.hpp"

#include <algorithm>
#include <filesystem>

#include "host/import/amass.hpp"
#include "host/io/npz.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/motion_formats.hpp"
#include "kernels/error.hpp"

namespace nrmf::cli {

Model load_model_option(const CommonOptions& o) {
  const std::string path = o.model.empty() ? shipped_model_path() : o.model;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error("no model at '" + path + "' (train one with: nrmf train --out " + path + ")");
  return load_model(path);
}

Backend open_backend(const CommonOptions& o) { return nrmf::open_backend({o.backend, o.vk_device}); }

void write_fit(const tto::TaskResult& r, const std::string& npy_path, const std::string& bvh_path, const std::string& npz_path) {
  const std::string npy_bytes = npy::format(positions_array(r.joints, r.motion.frames));
  const std::string bvh_bytes = bvh_path.empty() ? "" : bvh::format(to_bvh(r.motion));
  const std::string npz_bytes = npz_path.empty() ? "" : amass_npz_bytes(r.motion);
  io::write_file_atomic(npy_path, npy_bytes);
  if (!bvh_path.empty()) io::write_file_atomic(bvh_path, bvh_bytes);
  if (!npz_path.empty()) io::write_file_atomic(npz_path, npz_bytes);
}

std::vector<Eigen::Vector3d> read_joints(const std::string& path, long frames) { return joints_from_array(npy::read(path), frames, path); }

std::pair<std::vector<Eigen::Vector3d>, std::vector<double>> read_partial_joints(const std::string& joints_path,
                                                                                 const std::string& vis_path) {
  const npy::Array in = npy::read(joints_path);
  npy::require_shape(in, {-1, kCanonicalJoints, 3}, joints_path);
  return partial_joints_from_arrays(in, joints_path, npy::read(vis_path), vis_path);
}

}  // namespace nrmf::cli
