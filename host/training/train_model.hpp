// `nrmf train`'s pipeline: data directories -> training states -> noisy samples and
// cached targets per field -> three trained networks -> one model file with provenance.
#pragma once

#include <string>
#include <vector>

#include "host/model/model.hpp"
#include "host/training/targets.hpp"
#include "host/training/trainer.hpp"

namespace nrmf {

struct TrainModelOptions {
  Split split = Split::Trials;  // the train part alone trains, and the priors come from it
  std::vector<std::string> data_dirs;
  std::string out;
  std::string cache;      // target cache (HDF5); empty: OUT.targets.h5
  long samples = 200000;  // noisy samples per field
  TrainConfig train;      // shared by the three fields (checkpoint paths are derived)
  NoiseConfig noise;
  uint64_t seed = 0;
  std::string command;
  std::string amass_skeleton;  // body of AMASS .npz files in the data directories (none: not read)
  bool quiet = false;
  // The validation trials' states join D and the samples too. Such a model bounds
  // what a prior of perfect coverage gives the tasks on that split; it is never a shipped model.
  bool oracle_coverage = false;
  // Training states next to a frame step in which a joint turns faster than this (rad/s) are
  // left out of D (collect_states); 0: none are.
  double max_joint_speed = 0;
  // Hard negatives (host/training/task_states.hpp): states the tasks wrote on training clips, added
  // to every field's samples with their exact targets.
  std::vector<std::string> task_states;
  std::array<bool, 3> task_state_fields = {true, true, true};  // which fields (FieldKind order) get them
  // Under mpirun: split the target index's rows over the ranks (the targets do not change).
  bool shard_index = false;
  // The trajectory field's optimiser steps (host/training/trajectory_training.hpp; the batch, rate and
  // seed are the fields'); 0: the model has none.
  int trajectory_steps = 0;
  // The window denoiser's optimiser steps (host/training/window_denoiser_training.hpp, its own
  // batch and rate; the fields' seed); 0: the model has none.
  int denoiser_steps = 0;
};

struct FieldTrainReport {
  double target_seconds = 0, queries_per_second = 0;
  bool cache_hit = false;
  TrainStats stats;
};

Model train_model(const TrainModelOptions& o, std::array<FieldTrainReport, 3>* report);

// Features of noisy samples and of the clean data rows for a field (rows of 21 x in_dim).
std::vector<float> sample_features(const SampleSet& s, double fps);
std::vector<float> data_features(const FieldData& d, FieldKind kind);

// FNV-1a 64 of a file's bytes, as 16 hex digits (provenance).
std::string file_hash(const std::string& path);
std::string git_revision();

}  // namespace nrmf
