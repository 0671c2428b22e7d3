// Data set building: parallel import of every trial, states on non-frozen frames, HDF5 output.
#include "host/dataset/dataset.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "host/import/import.hpp"
#include "host/io/hdf5_file.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/states.hpp"
#include "kernels/error.hpp"

namespace nrmf {

namespace fs = std::filesystem;

std::vector<std::string> find_bvh_files(const std::vector<std::string>& dirs, bool with_npz) {
  std::vector<std::string> out;
  for (const auto& d : dirs) {
    std::error_code ec;
    if (!fs::is_directory(d, ec)) throw Error("data directory '" + d + "' does not exist");
    for (const auto& e : fs::recursive_directory_iterator(d))
      if (e.is_regular_file() && (e.path().extension() == ".bvh" || (with_npz && e.path().extension() == ".npz")))
        out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  if (out.empty())
    throw Error(with_npz ? "no .bvh or .npz files found in the data directories" : "no .bvh files found in the data directories");
  return out;
}

bool is_validation_trial(int k) { return k % 8 == 3; }

Split parse_split(const std::string& name) {
  if (name == "trials") return Split::Trials;
  if (name == "disjoint") return Split::Disjoint;
  throw Error("--split: unknown split '" + name + "' (use trials or disjoint)");
}

const char* split_name(Split s) { return s == Split::Trials ? "trials" : "disjoint"; }

const char* part_name(Part p, Split s) {
  if (p == Part::Train) return "train";
  if (s == Split::Trials) return "validation";
  return p == Part::Tune ? "tune" : "test";
}

std::string split_rule(Split s) {
  const std::string trials = "within each source folder, sorted by file name, trial k is validation iff k % 8 == 3";
  if (s == Split::Trials) return trials;
  return "test: CMU subject 06 (cmu/06_*), Bandai dataset-1 styles childish and giant, dataset-2 style exhausted; tune: of "
         "the others, within each source folder, sorted by file name, trial k iff k % 8 == 3; train: the rest";
}

bool is_disjoint_test_file(const std::string& path) {
  const fs::path p(path);
  const std::string stem = p.stem().string(), folder = p.parent_path().filename().string();
  if (folder == "cmu") return stem.rfind("06_", 0) == 0;
  // Bandai: dataset-N_<content>_<style>_<take>, the content's words joined by '-'.
  const size_t last = stem.rfind('_'), before = last == std::string::npos || last == 0 ? std::string::npos : stem.rfind('_', last - 1);
  if (before == std::string::npos) return false;
  const std::string style = stem.substr(before + 1, last - before - 1);
  if (stem.rfind("dataset-1_", 0) == 0) return style == "childish" || style == "giant";
  if (stem.rfind("dataset-2_", 0) == 0) return style == "exhausted";
  return false;
}

Part trial_part(const std::string& path, int index_in_folder, Split s) {
  if (s == Split::Disjoint && is_disjoint_test_file(path)) return Part::Test;
  return is_validation_trial(index_in_folder) ? Part::Tune : Part::Train;
}

namespace {

std::vector<double> flat(const std::vector<Quatd>& q) {
  std::vector<double> v;
  v.reserve(q.size() * 4);
  for (const auto& x : q) v.insert(v.end(), {x.w, x.x, x.y, x.z});
  return v;
}
std::vector<double> flat(const std::vector<Eigen::Vector3d>& p) {
  std::vector<double> v;
  v.reserve(p.size() * 3);
  for (const auto& x : p) v.insert(v.end(), {x.x(), x.y(), x.z()});
  return v;
}

}  // namespace

std::vector<Trial> import_trials(const std::vector<std::string>& dirs, const std::string& amass_skeleton, Split split) {
  const std::vector<std::string> files = find_bvh_files(dirs, !amass_skeleton.empty());
  std::vector<Trial> trials(files.size());
  std::vector<std::string> errors(files.size());
#pragma omp parallel for schedule(dynamic)
  for (size_t i = 0; i < files.size(); ++i) {
    try {
      trials[i].imported = import_file(files[i], false, amass_skeleton);
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
  }
  for (const auto& e : errors)
    if (!e.empty()) throw Error(e);
  // Position within its folder decides the split, so adding a source never reshuffles another.
  std::map<std::string, int> seen;
  for (size_t i = 0; i < files.size(); ++i) {
    Trial& t = trials[i];
    t.file = files[i];
    t.part = trial_part(files[i], seen[fs::path(files[i]).parent_path().string()]++, split);
    t.frozen.assign(size_t(t.imported.motion.frames), false);
    for (const auto& r : t.imported.report.frozen)
      for (int k = r.first; k <= r.last; ++k) t.frozen[size_t(k)] = true;
  }
  return trials;
}

void append_states(StateSet& to, const StateSet& more) {
  to.theta.insert(to.theta.end(), more.theta.begin(), more.theta.end());
  to.omega.insert(to.omega.end(), more.omega.begin(), more.omega.end());
  to.acc.insert(to.acc.end(), more.acc.begin(), more.acc.end());
  to.trial.insert(to.trial.end(), more.trial.begin(), more.trial.end());
  to.frame.insert(to.frame.end(), more.frame.begin(), more.frame.end());
  to.rows += more.rows;
}

namespace {

template <typename Keep>
StateSet collect_states_of(const std::vector<Trial>& trials, Keep keep, double max_joint_speed) {
  StateSet out;
  for (size_t i = 0; i < trials.size(); ++i) {
    if (!keep(trials[i])) continue;
    const MotionStates st = compute_states(trials[i].imported.motion);
    const auto& frozen = trials[i].frozen;
    const int J = st.joints;
    // Frame steps s (frame s to s + 1) in which some joint turns faster than max_joint_speed.
    std::vector<bool> jump(size_t(std::max(0, st.frames - 1)), false);
    if (max_joint_speed > 0)
      for (int s = 0; s + 1 < st.frames; ++s)
        for (int j = 0; j < J && !jump[size_t(s)]; ++j) jump[size_t(s)] = st.omega[size_t(s) * J + j].norm() > max_joint_speed;
    for (int t = 0; t + 2 < st.frames; ++t) {
      // A frozen frame has a false zero velocity: leave its states out.
      if (frozen[size_t(t)] || frozen[size_t(t + 1)] || frozen[size_t(t + 2)]) continue;
      // Row t reads steps t and t + 1, and its pose follows step t - 1.
      if (jump[size_t(t)] || jump[size_t(t + 1)] || (t > 0 && jump[size_t(t - 1)])) continue;
      for (int j = 0; j < J; ++j) {
        const Quatd& q = st.theta[size_t(t) * J + j];
        out.theta.insert(out.theta.end(), {q.w, q.x, q.y, q.z});
        const auto& w = st.omega[size_t(t) * J + j];
        const auto& a = st.acc[size_t(t) * J + j];
        out.omega.insert(out.omega.end(), {w.x(), w.y(), w.z()});
        out.acc.insert(out.acc.end(), {a.x(), a.y(), a.z()});
      }
      out.trial.push_back(int64_t(i));
      out.frame.push_back(t);
    }
  }
  out.rows = long(out.trial.size());
  return out;
}

}  // namespace

StateSet collect_states(const std::vector<Trial>& trials, bool validation, double max_joint_speed) {
  return collect_states_of(
      trials, [&](const Trial& t) { return t.held_out() == validation; }, max_joint_speed);
}

StateSet collect_part_states(const std::vector<Trial>& trials, Part part) {
  return collect_states_of(
      trials, [&](const Trial& t) { return t.part == part; }, 0.0);
}

DatasetSummary build_dataset(const DatasetOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Trial> trials = import_trials(o.data_dirs, o.amass_skeleton, o.split);
  io::AtomicOutput out(o.out);
  DatasetSummary s;
  {
    h5::File h = h5::File::create(out.temp_path());
    h.set_attr("/", "format", "nrmf-dataset");
    h.set_attr("/", "format_version", 1.0);
    h.set_attr("/", "fps", kInternalFps);
    h.set_attr("/", "conventions",
               "metres, seconds, radians; Y up; quaternions (w,x,y,z) w>=0; right perturbations; "
               "omega_t = Log(R_t^T R_{t+1}) fps; a_t = (omega_{t+1} - omega_t) fps");
    h.set_attr("/", "split", split_name(o.split));
    h.set_attr("/", "split_rule", split_rule(o.split));
    h.set_attr("/", "command", o.command);
    h.create_group("/trials");
    for (size_t i = 0; i < trials.size(); ++i) {
      const Imported& im = trials[i].imported;
      const Motion& m = im.motion;
      char name[32];
      std::snprintf(name, sizeof name, "/trials/%04zu", i);
      const std::string g = name;
      h.create_group(g);
      h.set_attr(g, "source", trials[i].file);
      h.set_attr(g, "profile", im.report.profile);
      h.set_attr(g, "split", part_name(trials[i].part, o.split));
      h.set_attr(g, "import_report", im.report.to_json().dump());
      h.write(g + "/offsets", flat(m.skeleton.offsets), {m.joints(), 3});
      h.write(g + "/root", flat(m.root), {m.frames, 3});
      h.write(g + "/rotations", flat(m.local), {m.frames, m.joints(), 4});
      h.write(g + "/positions", flat(m.joint_positions()), {m.frames, m.joints(), 3});
      h.write(g + "/frozen", std::vector<int64_t>(trials[i].frozen.begin(), trials[i].frozen.end()), {m.frames});
      ++s.trials;
      ++(trials[i].held_out() ? s.validation_trials : s.train_trials);
      if (trials[i].part == Part::Test) ++s.test_trials;
      s.frames += m.frames;
    }
    h.create_group("/states");
    const std::vector<Part> parts =
        o.split == Split::Trials ? std::vector<Part>{Part::Train, Part::Tune} : std::vector<Part>{Part::Train, Part::Tune, Part::Test};
    for (const Part part : parts) {
      const StateSet sp = collect_part_states(trials, part);
      const std::string g = std::string("/states/") + part_name(part, o.split);
      h.create_group(g);
      h.write(g + "/theta", sp.theta, {sp.rows, kModelledJoints, 4});
      h.write(g + "/omega", sp.omega, {sp.rows, kModelledJoints, 3});
      h.write(g + "/acc", sp.acc, {sp.rows, kModelledJoints, 3});
      h.write(g + "/trial", sp.trial, {sp.rows});
      h.write(g + "/frame", sp.frame, {sp.rows});
      (part == Part::Train ? s.train_states : s.validation_states) += sp.rows;
      if (part == Part::Test) s.test_states = sp.rows;
    }
  }
  out.commit();
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

StateSet load_states(const std::string& path, const std::string& split) {
  const h5::File h = h5::File::open(path);
  if (h.attr_string("/", "format") != "nrmf-dataset") throw Error(path + ": not an nrmf data set");
  const std::string g = "/states/" + split;
  if (!h.exists("/states") || !h.exists(g)) throw Error(path + ": no split '" + split + "'");
  StateSet s;
  std::vector<long> shape;
  s.theta = h.read_doubles(g + "/theta", &shape);
  if (shape.size() != 3 || shape[1] != kModelledJoints || shape[2] != 4) throw Error(path + ": " + g + "/theta has the wrong shape");
  s.rows = shape[0];
  s.omega = h.read_doubles(g + "/omega", &shape);
  if (shape.size() != 3 || shape[0] != s.rows || shape[2] != 3) throw Error(path + ": " + g + "/omega has the wrong shape");
  s.acc = h.read_doubles(g + "/acc", &shape);
  if (shape.size() != 3 || shape[0] != s.rows || shape[2] != 3) throw Error(path + ": " + g + "/acc has the wrong shape");
  s.trial = h.read_ints(g + "/trial", &shape);
  s.frame = h.read_ints(g + "/frame", &shape);
  return s;
}

}  // namespace nrmf
