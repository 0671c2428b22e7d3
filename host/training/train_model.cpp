// Training pipeline with a target cache keyed by the data, noise settings and seed.
#include "host/training/train_model.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "host/priors/rotation_prior.hpp"
#include "host/priors/motion_library.hpp"
#include "host/training/task_states.hpp"
#include "host/priors/window_prior.hpp"
#include "host/training/window_denoiser_training.hpp"
#include "host/training/trajectory_training.hpp"
#include "host/io/hdf5_file.hpp"
#include "host/io/text_file.hpp"
#include "kernels/error.hpp"
#include "kernels/parallel/cluster.hpp"

namespace nrmf {

std::vector<float> sample_features(const SampleSet& s, double fps) {
  const int D = field_in_dim(s.kind) * kModelledJoints;
  std::vector<float> x(size_t(s.n) * D);
  for (long i = 0; i < s.n; ++i) {
    const size_t o = size_t(i) * kModelledJoints;
    field_features(s.kind, &s.theta[o], s.omega.empty() ? nullptr : &s.omega[o], s.acc.empty() ? nullptr : &s.acc[o], fps,
                   &x[size_t(i) * D]);
  }
  return x;
}

std::vector<float> data_features(const FieldData& d, FieldKind kind) {
  const int D = field_in_dim(kind) * kModelledJoints;
  std::vector<float> x(size_t(d.n) * D);
  for (long i = 0; i < d.n; ++i) {
    const size_t o = size_t(i) * kModelledJoints;
    field_features(kind, &d.theta[o], &d.omega[o], &d.acc[o], d.fps, &x[size_t(i) * D]);
  }
  return x;
}

std::string file_hash(const std::string& path) {
  const std::string b = io::read_file(path);
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : b) h = (h ^ c) * 1099511628211ull;
  char s[17];
  std::snprintf(s, sizeof s, "%016llx", static_cast<unsigned long long>(h));
  return s;
}

std::string git_revision() {
  const std::string cmd = std::string("git -C '") + NRMF_SOURCE_DIR + "' rev-parse --short HEAD 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "unknown";
  char buf[64] = {0};
  const bool ok = std::fgets(buf, sizeof buf, p) != nullptr;
  pclose(p);
  std::string s = ok ? buf : "unknown";
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s.empty() ? "unknown" : s;
}

namespace {

mlp::FieldNetSpec spec_for(FieldKind k) {
  mlp::FieldNetSpec s;
  s.parents = mlp::modelled_parents();
  s.in_dim = field_in_dim(k);
  return s;
}

bool read_cache(const std::string& path, FieldKind k, const std::string& key, std::vector<float>& x, std::vector<float>& t,
                std::vector<float>& scale) {
  std::error_code ec;
  if (path.empty() || !std::filesystem::exists(path, ec)) return false;
  try {
    const h5::File h = h5::File::open(path);
    const std::string g = std::string("/") + field_name(k);
    if (!h.exists(g) || h.attr_string(g, "key") != key) return false;
    std::vector<long> shape;
    x = h.read_floats(g + "/x", &shape);
    t = h.read_floats(g + "/target", &shape);
    scale = h.read_floats(g + "/scale", &shape);
    return !t.empty() && x.size() == t.size() * size_t(field_in_dim(k) * kModelledJoints) && scale.size() == t.size();
  } catch (const Error&) {
    return false;  // an unreadable cache is rebuilt, not fatal
  }
}

// The cache holds one group per field; rewriting keeps the other fields' entries.
void write_cache(const std::string& path, FieldKind k, const std::string& key, const std::vector<float>& x, const std::vector<float>& t,
                 const std::vector<float>& scale) {
  struct Entry {
    std::string key;
    std::vector<float> x, t, s;
  };
  std::array<Entry, 3> e;
  for (int f = 0; f < 3; ++f) {
    if (FieldKind(f) == k) continue;
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) break;
    try {
      const h5::File h = h5::File::open(path);
      const std::string g = std::string("/") + field_name(FieldKind(f));
      if (!h.exists(g)) continue;
      std::vector<long> shape;
      e[f] = {h.attr_string(g, "key"), h.read_floats(g + "/x", &shape), h.read_floats(g + "/target", &shape),
              h.read_floats(g + "/scale", &shape)};
    } catch (const Error&) {
    }
  }
  e[int(k)] = {key, x, t, scale};
  io::AtomicOutput out(path);
  {
    h5::File h = h5::File::create(out.temp_path());
    h.set_attr("/", "format", "nrmf-target-cache");
    for (int f = 0; f < 3; ++f) {
      if (e[f].t.empty()) continue;
      const std::string g = std::string("/") + field_name(FieldKind(f));
      const long n = long(e[f].t.size());
      h.create_group(g);
      h.set_attr(g, "key", e[f].key);
      h.write(g + "/x", e[f].x, {n, long(e[f].x.size() / size_t(n))});
      h.write(g + "/target", e[f].t, {n});
      h.write(g + "/scale", e[f].s, {n});
    }
  }
  out.commit();
}

}  // namespace

Model train_model(const TrainModelOptions& o, std::array<FieldTrainReport, 3>* report) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Trial> trials = import_trials(o.data_dirs, o.amass_skeleton, o.split);
  StateSet train_states = collect_states(trials, false, o.max_joint_speed);
  if (o.oracle_coverage) append_states(train_states, collect_states(trials, true, o.max_joint_speed));
  if (train_states.rows == 0) throw Error("the data holds no training states");
  const FieldData data = FieldData::from_states(train_states, kInternalFps);
  nlohmann::json files = nlohmann::json::array();
  for (const auto& t : trials) files.push_back({{"file", t.file}, {"fnv1a64", file_hash(t.file)}, {"split", part_name(t.part, o.split)}});
  const std::string cache = o.cache.empty() ? o.out + ".targets.h5" : o.cache;
  const bool quiet = o.quiet || parallel::cluster_rank() != 0;
  const nlohmann::json noise = {{"pose_sigmas", o.noise.pose_sigmas},   {"motion_scales", o.noise.motion_scales},
                                {"theta_jitter", o.noise.theta_jitter}, {"omega_jitter", o.noise.omega_jitter},
                                {"candidates", o.noise.candidates},     {"neighbours", o.noise.neighbours}};
  TaskStates mined;
  nlohmann::json mined_files = nlohmann::json::array();
  for (const auto& f : o.task_states) {
    append_task_states(mined, read_task_states(f));
    mined_files.push_back({{"file", f}, {"fnv1a64", file_hash(f)}});
  }
  Model m;
  m.rotation_prior = estimate_rotation_prior(train_states);
  long prior_windows = 0;
  m.window_prior =
      estimate_window_prior(trials, o.oracle_coverage, kWindowPriorLength, kWindowPriorRank, kWindowPriorStride, &prior_windows);
  long library_frames = 0;
  const MotionClips library = training_clips(trials, o.oracle_coverage, &library_frames);
  const long library_clips = long(library.size());
  if (!library.empty()) m.motion_library = std::make_shared<MotionLibrary>(library);
  nlohmann::json fields = nlohmann::json::object();
  const bool root = parallel::cluster_rank() == 0;
  for (int k = 0; k < 3; ++k) {
    const FieldKind kind = FieldKind(k);
    FieldTrainReport& rep = (*report)[k];
    nlohmann::json key_json = {{"files", files}, {"noise", noise}, {"samples", o.samples}, {"seed", o.seed}, {"field", k}};
    if (o.oracle_coverage) key_json["oracle_coverage"] = true;  // absent otherwise, so existing caches stay valid
    if (o.max_joint_speed > 0) key_json["max_joint_speed"] = o.max_joint_speed;
    const std::string key = key_json.dump();
    std::vector<float> x, t, scale;
    const auto ts = std::chrono::steady_clock::now();
    // Rank 0 reads the cache and hands it on; on a miss every rank finds its share of the targets
    // and rank 0 writes the file one process would.
    rep.cache_hit = parallel::broadcast_flag(root && read_cache(cache, kind, key, x, t, scale));
    if (rep.cache_hit) {
      parallel::broadcast_floats(x);
      parallel::broadcast_floats(t);
      parallel::broadcast_floats(scale);
    } else {
      SampleSet s = make_noisy_samples(data, kind, o.samples, o.noise, o.seed * 7 + uint64_t(k));
      TargetFinder(data, kind, o.noise, o.shard_index).compute_on_ranks(s);
      x = sample_features(s, data.fps);
      t = s.target;
      scale = s.scale;
      if (root) write_cache(cache, kind, key, x, t, scale);
    }
    // The task states' targets are found afresh each time (a minute per field for 10^5 states),
    // so the noisy samples' cache serves every set of task states.
    const long noisy = long(t.size());
    const long mined_here = o.task_state_fields[size_t(k)] ? mined.n : 0;
    if (mined_here > 0) {
      SampleSet h = task_state_samples(mined, kind);
      TargetFinder(data, kind, o.noise, o.shard_index).compute_on_ranks(h);
      const std::vector<float> hx = sample_features(h, data.fps);
      x.insert(x.end(), hx.begin(), hx.end());
      t.insert(t.end(), h.target.begin(), h.target.end());
      scale.insert(scale.end(), h.scale.begin(), h.scale.end());
    }
    rep.target_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count();
    rep.queries_per_second =
        rep.cache_hit && mined_here == 0 ? 0 : double(rep.cache_hit ? mined_here : long(t.size())) / rep.target_seconds;
    if (!quiet)
      std::fprintf(stderr, "nrmf train: %s targets: %ld samples %s, %ld task states, in %.1f s\n", field_name(kind), noisy,
                   rep.cache_hit ? "from cache" : "computed", mined_here, rep.target_seconds);

    mlp::FieldNet& net = m.field(kind);
    net = mlp::FieldNet::create(spec_for(kind), o.seed * 31 + uint64_t(k));
    set_normalisation(net, x, long(t.size()));
    TrainConfig cfg = o.train;
    cfg.seed = o.seed * 131 + uint64_t(k);
    cfg.checkpoint = o.out + "." + field_name(kind) + ".ckpt.h5";
    const std::vector<float> clean = data_features(data, kind);
    const bool tty = isatty(2);
    const auto tt = std::chrono::steady_clock::now();
    int last_pct = -1;
    auto progress = [&](int step, int steps, double l1, double cl) {
      if (quiet) return;
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - tt).count();
      const int pct = int(100.0 * step / steps);
      if (!tty && pct / 10 == last_pct / 10 && step != steps) return;
      last_pct = pct;
      const double eta = el / std::max(1, step - rep.stats.resumed_from) * (steps - step);
      std::fprintf(stderr, "%snrmf train: %-12s step %5d/%d  L1 %.5f  clean %.5f  ETA %4.0f s%s", tty ? "\r" : "", field_name(kind), step,
                   steps, l1, cl, eta, tty && step != steps ? "" : "\n");
    };
    rep.stats = train_field(net, x, t, clean, cfg, progress);
    fields[field_name(kind)] = {{"steps", rep.stats.steps},           {"final_l1", rep.stats.l1},
                                {"final_clean", rep.stats.clean},     {"final_loss", rep.stats.loss},
                                {"train_seconds", rep.stats.seconds}, {"target_seconds", rep.target_seconds},
                                {"samples", long(t.size())},          {"task_states", mined_here}};
  }
  nlohmann::json trajectory = nullptr;
  if (o.trajectory_steps > 0) {
    TrajectoryTrainOptions to;
    to.train = o.train;
    to.train.steps = o.trajectory_steps;
    to.train.checkpoint.clear();
    to.train.resume = false;
    to.train.seed = o.seed;
    TrajectoryTrainReport tr;
    int last = 0;
    m.trajectory = train_trajectory_field(trials, o.oracle_coverage, to, &tr, [&](int step, int steps, double l1, double) {
      if (quiet || (step - last < steps / 20 && step != steps)) return;
      last = step;
      std::fprintf(stderr, "nrmf train: trajectory field step %d/%d, L1 %.5f m\n", step, steps, l1);
    });
    if (m.trajectory.empty() && !quiet)
      std::fprintf(stderr, "nrmf train: notice: no training window of %d frames; the model has no trajectory field\n", to.length);
    if (!m.trajectory.empty())
      trajectory = {{"length", to.length},
                    {"windows", tr.windows},
                    {"steps", to.train.steps},
                    {"sigma", {to.sigma_min, to.sigma_max}},
                    {"smooth_share", to.smooth_share},
                    {"mirror", to.mirror},
                    {"parameters", m.trajectory.net.param_count()},
                    {"final_l1", tr.stats.l1},
                    {"final_clean", tr.stats.clean},
                    {"train_seconds", tr.stats.seconds}};
  }
  nlohmann::json denoiser = nullptr;
  if (o.denoiser_steps > 0 && !m.window_prior.empty()) {
    WindowDenoiserTrainOptions dopt;
    dopt.steps = o.denoiser_steps;
    dopt.seed = o.seed;
    WindowDenoiserTrainReport dr;
    int last = 0;
    m.window_denoiser = train_window_denoiser(trials, o.oracle_coverage, m.window_prior, dopt, &dr, [&](int step, int steps, double loss) {
      if (quiet || (step - last < steps / 20 && step != steps)) return;
      last = step;
      std::fprintf(stderr, "nrmf train: window denoiser step %d/%d, loss %.4f\n", step, steps, loss);
    });
    if (!m.window_denoiser.empty())
      denoiser = {{"windows", dr.windows},
                  {"steps", dopt.steps},
                  {"hidden", dopt.hidden},
                  {"layers", dopt.layers},
                  {"batch", dopt.batch},
                  {"sigma", {dopt.sigma_min, dopt.sigma_max}},
                  {"parameters", m.window_denoiser.params.size()},
                  {"final_loss", dr.loss},
                  {"train_seconds", dr.seconds}};
  }
  m.provenance = {{"command", o.command},
                  {"git_revision", git_revision()},
                  {"seed", o.seed},
                  {"oracle_coverage", o.oracle_coverage},
                  {"split", split_name(o.split)},
                  {"split_rule", split_rule(o.split)},
                  {"files", files},
                  {"train_states", train_states.rows},
                  {"max_joint_speed", o.max_joint_speed},
                  {"task_states", {{"files", mined_files}, {"states", mined.n}}},
                  {"window_prior", {{"windows", prior_windows}, {"length", kWindowPriorLength}, {"rank", kWindowPriorRank}}},
                  {"motion_library", {{"clips", library_clips}, {"frames", library_frames}}},
                  {"noise", noise},
                  {"data_spread", {{"omega_per_frame", data.omega_spread}, {"acc_per_frame2", data.acc_spread}}},
                  {"optimiser",
                   {{"name", "AdamW"},
                    {"lr_max", o.train.lr_max},
                    {"lr_min", o.train.lr_min},
                    {"weight_decay", o.train.weight_decay},
                    {"batch_noisy", o.train.batch_noisy},
                    {"batch_clean", o.train.batch_clean},
                    {"loss", "l1_weight * mean|f(noisy) - d| + clean_weight * mean f(clean)"},
                    {"l1_weight", o.train.l1_weight},
                    {"clean_weight", o.train.clean_weight}}},
                  {"fields", fields},
                  {"trajectory_field", trajectory},
                  {"window_denoiser", denoiser},
                  {"total_seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}};
  if (!root) return m;
  save_model(m, o.out);
  for (int k = 0; k < 3; ++k) std::remove((o.out + "." + field_name(FieldKind(k)) + ".ckpt.h5").c_str());
  return m;
}

}  // namespace nrmf
