// The data set builder: every BVH under the data directories -> one HDF5 file of canonical
// motions and per-frame states (theta, omega, a) with a fixed trial-level split (docs/dataset.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "host/import/import.hpp"

namespace nrmf {

// Which trials a model may learn from (docs/dataset.md). Trials: within each source folder,
// sorted by name, trial k is validation iff k % 8 == 3, so validation holds the training subjects
// and styles. Disjoint: whole subjects and styles are the test part (CMU subject 06; Bandai
// dataset-1 styles childish and giant; dataset-2 style exhausted), and the k % 8 == 3 rule on the
// rest gives the tuning part; only the train part trains.
enum class Split { Trials, Disjoint };
// Tune is the trials split's validation part: held out, and what its experiments report on.
enum class Part { Train, Tune, Test };
Split parse_split(const std::string& name);  // "trials" or "disjoint"; throws nrmf::Error otherwise
const char* split_name(Split s);
// The part's name in data set files and provenance: train, validation (trials) or tune, test.
const char* part_name(Part p, Split s);
std::string split_rule(Split s);  // the rule in words, recorded in data set files and models
// Whether a file's subject or style is in the disjoint split's test part (by its file name:
// cmu/06_*.bvh, dataset-1_*_childish_*, dataset-1_*_giant_*, dataset-2_*_exhausted_*).
bool is_disjoint_test_file(const std::string& path);
// The part of the index_in_folder-th file (sorted by name) of its source folder.
Part trial_part(const std::string& path, int index_in_folder, Split s);

struct DatasetOptions {
  Split split = Split::Trials;
  std::vector<std::string> data_dirs;
  std::string out;
  std::string command;         // recorded in the file's provenance
  std::string amass_skeleton;  // body of AMASS .npz files (none: they are not read)
};

struct DatasetSummary {
  // validation: every held-out trial (the tune and test parts together in the disjoint split).
  int trials = 0, train_trials = 0, validation_trials = 0, test_trials = 0;
  long frames = 0, train_states = 0, validation_states = 0, test_states = 0;
  double seconds = 0;
};

// Sorted paths of every .bvh below the directories; throws when none are found.
// Every .bvh (and .npz, when `with_npz`) under the directories, sorted.
std::vector<std::string> find_bvh_files(const std::vector<std::string>& dirs, bool with_npz = false);
// The trials split's rule: within each source folder, sorted by name, trial k is validation iff
// k % 8 == 3.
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
  Part part = Part::Train;
  bool held_out() const { return part != Part::Train; }  // not a training trial (validation, tune or test)
  Imported imported;
  std::vector<bool> frozen;  // per output frame
};
// AMASS .npz files join when `amass_skeleton` names their body (see import_file).
std::vector<Trial> import_trials(const std::vector<std::string>& dirs, const std::string& amass_skeleton = "", Split split = Split::Trials);
// Rows t of every trial of the split with frames t..t+2 present and not frozen. max_joint_speed
// (rad/s, > 0) also leaves out the rows next to a frame step in which some joint turns faster:
// capture artefacts such as a twist flipping 170 degrees in one frame while no joint moves.
StateSet collect_states(const std::vector<Trial>& trials, bool validation, double max_joint_speed = 0);
// The same over the trials of one part.
StateSet collect_part_states(const std::vector<Trial>& trials, Part part);

}  // namespace nrmf
