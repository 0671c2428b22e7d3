// AMASS as its users keep it (docs/benchmarks.md): DIR/<sub-dataset>/<subject>/<clip>.npz in the
// SMPL+H release (`*_poses.npz`), the SMPL-X release (`*_stageii.npz`) or HuMoR's processed layout
// (`*_frames_30_fps.npz`), split by sub-dataset name as NRDF / PoseNDF / NRMF and HuMoR split it.
#pragma once

#include <string>
#include <vector>

#include "host/import/amass.hpp"

namespace nrmf::benchmark {

// "test": Transitions_mocap, SSM_synced (NRDF, PoseNDF, NRMF); "humor": Transitions_mocap,
// HumanEva; anything else: a comma list of sub-dataset folder names. Throws nrmf::Error on an
// empty list.
std::vector<std::string> amass_split(const std::string& split);

struct AmassFile {
  std::string path, dataset, name;  // name: the path under the root, without .npz
};
// Every motion file (`*_poses.npz`, `*_stageii.npz`, `*_fps.npz`) of those sub-datasets under
// root, sorted by path; shape and model files end otherwise. Throws
// nrmf::Error when root is not a folder or none of the sub-datasets is there.
std::vector<AmassFile> find_amass_files(const std::string& root, const std::vector<std::string>& datasets);

struct AmassClip {
  AmassFile file;
  Motion motion;              // 30 fps on the body (its betas' when the body is a model)
  std::vector<double> betas;  // the file's (empty when it has none)
  AmassSource source;         // its own rate and length before resampling
};
AmassClip read_amass_clip(const AmassFile& file, const AmassBody& body);

}  // namespace nrmf::benchmark
