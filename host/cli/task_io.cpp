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

nlohmann::json stages_json(const std::vector<tto::StageReport>& stages) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& st : stages) {
    out.push_back({{"name", st.name},
                   {"iterations", st.iterations},
                   {"energy_start", st.energy_start},
                   {"energy_end", st.energy_end},
                   {"last_relative_change", st.last_relative_change},
                   {"converged", st.converged}});
  }
  return out;
}

bool all_converged(const std::vector<tto::StageReport>& stages) {
  return std::all_of(stages.begin(), stages.end(), [](const auto& s) { return s.converged; });
}

std::string amass_npz_bytes(const Motion& m) { return npz::format(amass_members(m), true); }

void write_fit(const tto::TaskResult& r, const std::string& npy_path, const std::string& bvh_path, const std::string& npz_path) {
  const std::string npy_bytes = npy::format(positions_array(r.joints, r.motion.frames));
  const std::string bvh_bytes = bvh_path.empty() ? "" : bvh::format(to_bvh(r.motion));
  const std::string npz_bytes = npz_path.empty() ? "" : amass_npz_bytes(r.motion);
  io::write_file_atomic(npy_path, npy_bytes);
  if (!bvh_path.empty()) io::write_file_atomic(bvh_path, bvh_bytes);
  if (!npz_path.empty()) io::write_file_atomic(npz_path, npz_bytes);
}

std::vector<Eigen::Vector3d> read_joints(const std::string& path, long frames) {
  const npy::Array in = npy::read(path);
  npy::require_shape(in, {frames, kCanonicalJoints, 3}, path);
  npy::require_finite(in, path);
  std::vector<Eigen::Vector3d> y(size_t(in.shape[0]) * kCanonicalJoints);
  for (size_t i = 0; i < y.size(); ++i) y[i] = Eigen::Vector3d(in.data[3 * i], in.data[3 * i + 1], in.data[3 * i + 2]);
  return y;
}

std::pair<std::vector<Eigen::Vector3d>, std::vector<double>> read_partial_joints(const std::string& joints_path,
                                                                                 const std::string& vis_path) {
  const npy::Array in = npy::read(joints_path);
  npy::require_shape(in, {-1, kCanonicalJoints, 3}, joints_path);
  const npy::Array v = npy::read(vis_path);
  npy::require_shape(v, {in.shape[0], kCanonicalJoints}, vis_path);
  npy::require_finite(v, vis_path);
  std::vector<Eigen::Vector3d> y(size_t(in.shape[0]) * kCanonicalJoints);
  std::vector<double> w(v.data.begin(), v.data.end());
  for (size_t i = 0; i < y.size(); ++i) {
    if (w[i] < 0 || w[i] > 1)
      throw Error(vis_path + ": visibility must lie in [0, 1], found " + std::to_string(w[i]) + " at " + npy::index_string(v.shape, i));
    y[i] = Eigen::Vector3d(in.data[3 * i], in.data[3 * i + 1], in.data[3 * i + 2]);
    if (w[i] > 0 && !y[i].allFinite())
      throw Error(joints_path + ": non-finite value at " + npy::index_string({in.shape[0], kCanonicalJoints}, i) +
                  " of a seen joint (hidden ones need visibility 0)");
  }
  return {y, w};
}

}  // namespace nrmf::cli
