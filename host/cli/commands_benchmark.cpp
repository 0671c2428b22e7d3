// `nrmf benchmark TASK`: the paper's protocols on the datasets in their own layouts
// (docs/benchmarks.md): `benchmark denoise --amass DIR` and `benchmark inbetween --lafan1 DIR`.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "host/benchmark/denoise_benchmark.hpp"
#include "host/benchmark/fit2d_benchmark.hpp"
#include "host/benchmark/inbetween_benchmark.hpp"
#include "host/cli/cli.hpp"
#include "host/cli/progress.hpp"
#include "host/cli/task_io.hpp"
#include "host/import/import.hpp"
#include "host/model/backend.hpp"
#include "host/priors/motion_library.hpp"
#include "kernels/error.hpp"

namespace nrmf::cli {

namespace {

struct DenoiseBenchmarkArgs {
  std::string amass, body, split = "test", protocol = "nrmf", noise = "joints:0.04", out;
  int windows = 0;
  bool ablations = false, keep_scale = false;
};

void run_benchmark_denoise(const DenoiseBenchmarkArgs& a, const CommonOptions& given) {
  CommonOptions o = given;
  if (!o.seed_given) o.seed = 1;
  apply_common_options(o);
  benchmark::DenoiseBenchmarkOptions opt;
  opt.protocol = benchmark::denoise_protocol(a.protocol);
  opt.noise = parse_noise(a.noise);
  opt.seed = o.seed;
  opt.max_windows = a.windows;
  opt.ablations = a.ablations;
  opt.denoise.priors.use = tto::Priors().without("library");
  opt.denoise.normalise_body_scale = !a.keep_scale;
  require_output_dir(a.out);  // its parent must exist; OUT itself is made
  const std::vector<std::string> datasets = benchmark::amass_split(a.split);
  std::vector<benchmark::AmassFile> files = benchmark::find_amass_files(a.amass, datasets);
  std::vector<std::string> excluded;
  if (opt.protocol.humor_exclusions)
    std::erase_if(files, [&](const benchmark::AmassFile& f) { return benchmark::humor_excluded(f) && (excluded.push_back(f.name), true); });
  // The body: an SMPL-family model shapes each clip's skeleton by its betas and gives Vtx; a BVH
  // gives the bone lengths only; none: the canonical body.
  std::shared_ptr<const AmassBody> body =
      a.body.empty() ? std::make_shared<const AmassBody>(amass_body_of(canonical_body())) : cached_amass_body(a.body);
  std::shared_ptr<const SmplModel> mesh;
  if (!a.body.empty() && is_smpl_model_path(a.body)) mesh = cached_smpl_model(a.body);
  opt.body = mesh.get();
  std::vector<benchmark::AmassClip> clips;
  {
    Progress reading("nrmf benchmark denoise: reading", int(files.size()), "clips");
    for (const auto& f : files) {
      clips.push_back(benchmark::read_amass_clip(f, *body));
      reading.update(int(clips.size()));
    }
  }
  const Model model = load_model_option(o);
  const Backend backend = open_backend(o);
  const FieldSet fields = backend.fields(model);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<benchmark::BenchmarkWindow> windows = benchmark::denoise_windows(clips, opt.protocol.window, opt.max_windows);
  Progress progress("nrmf benchmark denoise", int(windows.size()), "windows");
  const benchmark::DenoiseBenchmark b =
      benchmark::run_denoise_benchmark(model, fields, clips, std::move(windows), opt, [&](int done, int) { progress.update(done); });
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json clip_list = nlohmann::json::array();
  for (const auto& c : clips)
    clip_list.push_back({{"file", c.file.name},
                         {"dataset", c.file.dataset},
                         {"fps", c.source.fps},
                         {"frames", c.source.frames},
                         {"frames_30fps", c.motion.frames}});
  nlohmann::json config = {{"command", o.command_line},
                           {"benchmark", "denoise"},
                           {"dataset_root", a.amass},
                           {"split", a.split},
                           {"sub_datasets", datasets},
                           {"protocol", opt.protocol.name},
                           {"window", opt.protocol.window},
                           {"excluded", excluded},
                           {"noise", opt.noise.to_string()},
                           {"seed", opt.seed},
                           {"max_windows", opt.max_windows},
                           {"windows", b.windows.size()},
                           {"ablations", opt.ablations},
                           {"body", a.body.empty() ? "canonical" : a.body},
                           {"priors", opt.denoise.priors.use.to_string()},
                           {"body_scale_normalised", opt.denoise.normalise_body_scale},
                           {"gaussian_sigma_frames", b.best_sigma},
                           {"threads", o.threads},
                           {"backend", backend.name()},
                           {"seconds", seconds},
                           {"clips", clip_list}};
  config.update(benchmark::provenance(o.model.empty() ? shipped_model_path() : o.model));
  benchmark::write_benchmark(a.out, benchmark::denoise_benchmark_files(b, clips, opt, o.command_line), config);
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : b.rows)
    rows.push_back({{"method", r.method}, {"mpjpe_mm", r.mean.mpjpe_mm}, {"acc_err", r.mean.acc_err}, {"seconds", r.mean.seconds}});
  write_metrics(o, {{"command", "benchmark denoise"}, {"windows", b.windows.size()}, {"seconds", seconds}, {"rows", rows}});
  const benchmark::BenchmarkRow& nrmf_row = b.rows[2];
  std::printf(
      "nrmf benchmark denoise: %zu windows of %zu clips, NRMF %.2f mm MPJPE (noisy %.2f, Gaussian %.2f), %.2f s per window; "
      "%s/summary.md\n",
      b.windows.size(), clips.size(), nrmf_row.mean.mpjpe_mm, b.rows[0].mean.mpjpe_mm, b.rows[1].mean.mpjpe_mm, nrmf_row.mean.seconds,
      a.out.c_str());
}

struct InbetweenBenchmarkArgs {
  std::string lafan1, map, gaps = "5,15,30,45", out;
  int windows = 0;
  bool ablations = false, library_train = false;
};

std::vector<int> parse_gaps(const std::string& text) {
  std::vector<int> gaps;
  size_t at = 0;
  while (at <= text.size()) {
    const size_t comma = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, comma - at);
    char* end = nullptr;
    const long g = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != 0 || g < 1) throw Error("--gaps must be a comma list of positive frame counts, not '" + text + "'");
    gaps.push_back(int(g));
    at = comma + 1;
  }
  return gaps;
}

void run_benchmark_inbetween(const InbetweenBenchmarkArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  benchmark::InbetweenBenchmarkOptions opt;
  opt.protocol.gaps = parse_gaps(a.gaps);
  benchmark::check_protocol(opt.protocol);
  opt.max_windows = a.windows;
  opt.ablations = a.ablations;
  require_output_dir(a.out);
  const std::string map_path = a.map.empty() ? std::string(NRMF_SOURCE_DIR) + "/maps/lafan1.json" : a.map;
  const SourceProfile map = read_joint_map(map_path);
  const std::vector<benchmark::Lafan1File> files = benchmark::find_lafan1_files(a.lafan1);
  const auto& p = opt.protocol;
  auto training = [&](const benchmark::Lafan1File& f) {
    return std::find(p.train_subjects.begin(), p.train_subjects.end(), f.subject) != p.train_subjects.end();
  };
  benchmark::Lafan1StatsBuilder stats_builder;
  std::vector<benchmark::Lafan1Clip> clips;
  MotionClips library_clips;  // --library-train: the training actors' canonical joints
  nlohmann::json train_list = nlohmann::json::array(), test_list = nlohmann::json::array();
  {
    Progress reading("nrmf benchmark inbetween: reading", int(files.size()), "files");
    int done = 0;
    for (const auto& f : files) {
      if (training(f)) {
        const bvh::File file = bvh::read(f.path);
        stats_builder.add(benchmark::lafan1_anim(file));
        train_list.push_back({{"file", f.name}, {"frames", file.frames}});
        if (a.library_train) library_clips.push_back(import_bvh(file, f.path, false, &map).motion.joint_positions());
      } else if (f.subject == p.test_subject) {
        clips.push_back(benchmark::read_lafan1_clip(f, map));
        test_list.push_back({{"file", f.name}, {"frames", clips.back().anim.frames}});
      }
      reading.update(++done);
    }
  }
  if (clips.empty()) throw Error("--lafan1 " + a.lafan1 + ": no " + p.test_subject + " file (the test actor)");
  const benchmark::Lafan1Stats stats = stats_builder.finish();
  const std::unique_ptr<MotionLibrary> library = a.library_train ? std::make_unique<MotionLibrary>(library_clips) : nullptr;
  opt.library = library.get();
  const Model model = load_model_option(o);
  const Backend backend = open_backend(o);
  const FieldSet fields = backend.fields(model);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<benchmark::InbetweenWindowRef> windows = benchmark::lafan1_test_windows(clips, p, opt.max_windows);
  Progress progress("nrmf benchmark inbetween", int(windows.size()), "windows");
  const benchmark::InbetweenBenchmark b = benchmark::run_inbetween_benchmark(model, fields, clips, stats, std::move(windows), opt,
                                                                             [&](int done, int) { progress.update(done); });
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json config = {{"command", o.command_line},
                           {"benchmark", "inbetween"},
                           {"dataset_root", a.lafan1},
                           {"map", map_path},
                           {"train_subjects", p.train_subjects},
                           {"test_subject", p.test_subject},
                           {"window", p.window},
                           {"offset", p.offset},
                           {"context", p.n_past},
                           {"gaps", p.gaps},
                           {"max_windows", opt.max_windows},
                           {"windows", b.windows.size()},
                           {"training_windows", stats.windows},
                           {"ablations", opt.ablations},
                           {"library_train", a.library_train},
                           {"priors", opt.inbetween.priors.use.to_string()},
                           {"iterations", opt.inbetween.iterations},
                           {"threads", o.threads},
                           {"backend", backend.name()},
                           {"seconds", seconds},
                           {"train_files", train_list},
                           {"test_files", test_list}};
  config.update(benchmark::provenance(o.model.empty() ? shipped_model_path() : o.model));
  benchmark::write_benchmark(a.out, benchmark::inbetween_benchmark_files(b, clips, stats, opt, o.command_line), config);
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : b.rows)
    for (size_t g = 0; g < p.gaps.size(); ++g)
      rows.push_back(
          {{"method", r.method}, {"gap", p.gaps[g]}, {"l2q", r.gaps[g].l2q()}, {"l2p", r.gaps[g].l2p()}, {"npss", r.gaps[g].npss()}});
  write_metrics(o, {{"command", "benchmark inbetween"}, {"windows", b.windows.size()}, {"seconds", seconds}, {"rows", rows}});
  const size_t last = p.gaps.size() - 1;
  std::printf(
      "nrmf benchmark inbetween: %zu windows of %zu files, gap %d L2P: NRMF %.4f, interpolation %.4f, zero-velocity %.4f; %s/summary.md\n",
      b.windows.size(), clips.size(), p.gaps[last], b.rows[2].gaps[last].l2p(), b.rows[1].gaps[last].l2p(), b.rows[0].gaps[last].l2p(),
      a.out.c_str());
}

struct Fit2dBenchmarkArgs {
  std::string threedpw, body, split = "test", init, out;
  int windows = 0;
  bool ablations = false;
};

// Where 3DPW's converted pickles are kept between runs: the user's cache, one folder per source.
std::string threedpw_cache(const std::string& dir, const std::string& split) {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  const char* home = std::getenv("HOME");
  const std::filesystem::path base = xdg && *xdg ? std::filesystem::path(xdg) : std::filesystem::path(home ? home : "/tmp") / ".cache";
  char tag[32];
  std::snprintf(tag, sizeof tag, "%016zx", std::hash<std::string>{}(std::filesystem::absolute(dir).lexically_normal().string()));
  return (base / "nrmf" / ("3dpw-" + split + "-" + tag)).string();
}

void run_benchmark_fit2d(const Fit2dBenchmarkArgs& a, const CommonOptions& given) {
  CommonOptions o = given;
  if (!o.seed_given) o.seed = 1;
  apply_common_options(o);
  require_output_dir(a.out);
  if (!is_smpl_model_path(a.body)) throw Error("--body must be an SMPL-family model .npz (3DPW's truth is SMPL parameters)");
  const std::shared_ptr<const SmplModel> body = cached_smpl_model(a.body);
  if (!a.init.empty() && !std::filesystem::is_directory(a.init)) throw Error("--init " + a.init + ": not a folder");
  const std::vector<std::string> files = benchmark::threedpw_sequence_files(a.threedpw, a.split, threedpw_cache(a.threedpw, a.split));
  benchmark::Fit2dBenchmarkOptions opt;
  opt.max_windows = a.windows;
  opt.ablations = a.ablations;
  opt.seed = o.seed;
  opt.init_dir = a.init;
  opt.fit.priors.use = tto::Priors().without("library");
  const Model model = load_model_option(o);
  const Backend backend = open_backend(o);
  const FieldSet fields = backend.fields(model);
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<Progress> progress;  // the window count is known once the sequences are read
  const benchmark::Fit2dBenchmark b = benchmark::run_fit2d_benchmark(model, fields, *body, files, opt, [&](int done, int total) {
    if (!progress) progress = std::make_unique<Progress>("nrmf benchmark fit2d", total, "windows");
    progress->update(done);
  });
  if (progress) progress->finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json config = {{"command", o.command_line},
                           {"benchmark", "fit2d"},
                           {"dataset_root", a.threedpw},
                           {"split", a.split},
                           {"sequences", b.sequences},
                           {"tracks", b.tracks},
                           {"windows", b.windows.size()},
                           {"valid_frames", b.valid_frames},
                           {"window", opt.window},
                           {"max_windows", opt.max_windows},
                           {"init", a.init.empty() ? "synthetic" : a.init},
                           {"seed", opt.seed},
                           {"body", a.body},
                           {"ablations", opt.ablations},
                           {"priors", opt.fit.priors.use.to_string()},
                           {"iterations", opt.fit.iterations},
                           {"threads", o.threads},
                           {"backend", backend.name()},
                           {"seconds", seconds}};
  config.update(benchmark::provenance(o.model.empty() ? shipped_model_path() : o.model));
  benchmark::write_benchmark(a.out, benchmark::fit2d_benchmark_files(b, opt, o.command_line), config);
  const benchmark::Fit2dScore nrmf_row = b.rows[2].mean(), start = b.rows[0].mean();
  write_metrics(o, {{"command", "benchmark fit2d"}, {"windows", b.windows.size()}, {"seconds", seconds}, {"mpjpe_mm", nrmf_row.mpjpe}});
  std::printf(
      "nrmf benchmark fit2d: %zu windows of %zu tracks, NRMF %.2f mm MPJPE, %.2f PA-MPJPE (initial estimate %.2f, %.2f); %s/summary.md\n",
      b.windows.size(), b.tracks, nrmf_row.mpjpe, nrmf_row.pa_mpjpe, start.mpjpe, start.pa_mpjpe, a.out.c_str());
}

}  // namespace

void register_benchmark(CLI::App& app, CommonOptions& o) {
  CLI::App* bench = app.add_subcommand("benchmark", "The paper's protocols on the datasets in their own layouts (docs/benchmarks.md)");
  bench->require_subcommand(1);
  auto a = std::make_shared<DenoiseBenchmarkArgs>();
  CLI::App* c = bench->add_subcommand("denoise", "AMASS denoising: noisy joints of test-split windows, every row on the same draws");
  c->add_option("--amass", a->amass, "AMASS root: DIR/<sub-dataset>/<subject>/*_poses.npz, *_stageii.npz or HuMoR's *_fps.npz")->required();
  c->add_option("--body", a->body,
                "SMPL-family model .npz (the clips' skeletons from their betas, and the Vtx column) or a BVH whose bone lengths to use; "
                "default: the canonical body");
  c->add_option("--split", a->split,
                "test (Transitions_mocap, SSM_synced: NRDF, PoseNDF, NRMF), humor (Transitions_mocap, HumanEva) or a comma list of "
                "sub-dataset folders")
      ->capture_default_str();
  c->add_option("--protocol", a->protocol, "nrmf (90-frame windows) or humor (60-frame windows, its three excluded HumanEva clips)")
      ->capture_default_str();
  c->add_option("--noise", a->noise, "joints:SIGMA_M (Gaussian on the 22 joints) or euler:DEGREES (RoHM's, on every joint's Euler angles)")
      ->capture_default_str();
  c->add_option("--windows", a->windows, "At most this many windows, dealt round-robin over the clips (0: all)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  c->add_flag("--ablations", a->ablations, "Also every prior left out of the default and every prior alone (two runs each per window)");
  c->add_flag("--keep-scale", a->keep_scale, "Denoise at each body's own size (as nrmf denoise --keep-scale)");
  c->add_option("--out", a->out, "Folder for summary.md, metrics.csv, windows.csv, config.json")->required();
  add_common_options(c, o);
  c->callback([a, &o] { run_benchmark_denoise(*a, o); });

  auto f = std::make_shared<Fit2dBenchmarkArgs>();
  CLI::App* m = bench->add_subcommand("fit2d", "3DPW monocular fitting: COCO-18 keypoints and the moving camera, VIBE's metrics");
  m->add_option("--3dpw", f->threedpw, "3DPW root (sequenceFiles/<split>/*.pkl), a folder of its .pkl files, or of converted .npz")
      ->required();
  m->add_option("--body", f->body, "SMPL-family model .npz for the truth and the meshes (SMPL's neutral model, as VIBE)")->required();
  m->add_option("--split", f->split, "sequenceFiles sub-folder")->capture_default_str();
  m->add_option("--init", f->init,
                "Folder of per-frame estimates SEQUENCE_PERSON.npz (poses (N,72), betas, trans (N,3); camera coordinates); default: "
                "the synthetic estimate of results/fit2d");
  m->add_option("--windows", f->windows, "At most this many 90-frame windows, dealt round-robin over the tracks (0: all)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  m->add_flag("--ablations", f->ablations, "Also every prior left out of the default and every prior alone");
  m->add_option("--out", f->out, "Folder for summary.md, metrics.csv, windows.csv, config.json")->required();
  add_common_options(m, o);
  m->callback([f, &o] { run_benchmark_fit2d(*f, o); });

  auto b = std::make_shared<InbetweenBenchmarkArgs>();
  CLI::App* i = bench->add_subcommand("inbetween", "LaFAN1 in-betweening: the official windows, baselines and L2Q / L2P / NPSS");
  i->add_option("--lafan1", b->lafan1, "Folder of LaFAN1's BVH files (THEME_subjectN.bvh, as lafan1.zip unpacks)")->required();
  i->add_option("--map", b->map, "Joint map of the rig (default: the shipped maps/lafan1.json)");
  i->add_option("--gaps", b->gaps, "Transition lengths in frames")->capture_default_str();
  i->add_option("--windows", b->windows, "At most this many test windows, dealt round-robin over the files (0: all 2232)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  i->add_flag("--ablations", b->ablations, "Also every prior left out of the default and every prior alone");
  i->add_flag("--library-train", b->library_train,
              "Also a row with the training actors' motion (subject1-4, imported) as the motion library instead of the model's");
  i->add_option("--out", b->out, "Folder for summary.md, metrics.csv, windows.csv, config.json")->required();
  add_common_options(i, o);
  i->callback([b, &o] { run_benchmark_inbetween(*b, o); });
}

}  // namespace nrmf::cli
