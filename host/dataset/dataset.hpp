// The data set builder: every BVH under the data directories -> one HDF5 file of canonical
// motions and per-frame states (theta, omega, a) with a fixed trial-level split (docs/dataset.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "host/import/import.hpp"

namespace nrmf {

struct DatasetOptions {
  std::vector<std::string> data_dirs;
  std::string out;
  std::string command;         // recorded in the file's provenance
  std::string amass_skeleton;  // body of AMASS .npz files (none: they are not read)
};

struct DatasetSummary {
  int trials = 0, train_trials = 0, validation_trials = 0;
  long frames = 0, train_states = 0, validation_states = 0;
  double seconds = 0;
};

// Sorted paths of every .bvh below the directories; throws when none are found.
// Every .bvh (and .npz, when `with_npz`) under the directories, sorted.
std::vector<std::string> find_bvh_files(const std::vector<std::string>& dirs, bool with_npz = false);
// The split rule: within each source folder, sorted by name, trial k is validation iff k % 8 == 3.
bool is_validation_trial(int index_in_folder);

DatasetSummary build_dataset(const DatasetOptions& options);

// States of one split as flat arrays: theta (N,21,4) wxyz, omega (N,21,3), acc (N,21,3).
struct StateSet {
  long rows = 0;
  std::vector<double> theta, omega, acc;
  std::vector<int64_t> trial, frame;
};
StateSet load_states(const std::string& path, const std::string& split);
void append_states(StateSet& to, const StateSet& more);

// The in-memory form the builder and the trainer share: every trial imported, split assigned.
struct Trial {
  std::string file;
  bool validation = false;
  Imported imported;
  std::vector<bool> frozen;  // per output frame
};
// AMASS .npz files join when `amass_skeleton` names their body (see import_file).
std::vector<Trial> import_trials(const std::vector<std::string>& dirs, const std::string& amass_skeleton = "");
// Rows t of every trial of the split with frames t..t+2 present and not frozen. max_joint_speed
// (rad/s, > 0) also leaves out the rows next to a frame step in which some joint turns faster:
// capture artefacts such as a twist flipping 170 degrees in one frame while no joint moves.
StateSet collect_states(const std::vector<Trial>& trials, bool validation, double max_joint_speed = 0);

}  // namespace nrmf
