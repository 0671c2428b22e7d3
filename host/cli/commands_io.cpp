// `nrmf convert` (any supported BVH -> canonical BVH [+ joints .npy]) and `nrmf dataset`
// (data directories -> one HDF5 data set), DESIGN §3-§4.
#include <chrono>
#include <cstdio>

#include <filesystem>

#include "host/motion/motion_formats.hpp"
#include "host/cli/batch.hpp"
#include "host/cli/cli.hpp"
#include "host/dataset/dataset.hpp"
#include "host/cli/task_io.hpp"
#include "host/import/amass.hpp"
#include "host/import/import.hpp"
#include "host/io/text_file.hpp"

namespace nrmf::cli {

namespace {

struct ConvertArgs {
  std::string in, out, joints, npz, skeleton, map;
  InputFrameArgs frame;
  bool force = false;
};

// The import's accuracy: the largest distance of a canonical joint from the source's mapped joint
// at the output frames that hit a source frame.
double worst_mapped_residual(const Imported& im) {
  const std::vector<Eigen::Vector3d> P = im.motion.joint_positions();
  double worst = 0;
  for (int t = 0; t < im.motion.frames && size_t(t) < im.exact.size(); ++t)
    if (im.exact[size_t(t)])
      for (int j = 0; j < kCanonicalJoints; ++j) {
        const size_t i = size_t(t) * kCanonicalJoints + size_t(j);
        worst = std::max(worst, (P[i] - im.source_positions[i]).norm());
      }
  return worst;
}

void run_convert(const ConvertArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  require_output("--out", a.out, ".bvh");
  if (!a.joints.empty()) require_output("--joints", a.joints, ".npy");
  if (!a.npz.empty()) require_output("--npz", a.npz, ".npz");
  const auto t0 = std::chrono::steady_clock::now();
  const Imported im =
      lower_extension(a.in) == ".bvh" ? read_rig(a.in, a.map, a.frame).imported : import_file(a.in, false, a.skeleton, a.map);
  const auto t1 = std::chrono::steady_clock::now();
  // Both outputs are formatted before either is written, so an error leaves neither behind.
  const std::string bvh_bytes = bvh::format(to_bvh(im.motion));
  const std::string npy_bytes = a.joints.empty() ? "" : npy::format(positions_array(im.motion));
  const std::string npz_bytes = a.npz.empty() ? "" : amass_npz_bytes(im.motion);
  io::write_file_atomic(a.out, bvh_bytes);
  if (!a.joints.empty()) io::write_file_atomic(a.joints, npy_bytes);
  if (!a.npz.empty()) io::write_file_atomic(a.npz, npz_bytes);
  const auto t2 = std::chrono::steady_clock::now();

  const ImportReport& r = im.report;
  const double height = body_height(im.motion.joint_positions(), im.motion.frames), residual = worst_mapped_residual(im);
  std::fprintf(stderr, "nrmf convert: %s (%s, %d frames at %.4g fps) -> %s (%d frames at 30 fps)\n", a.in.c_str(), r.profile.c_str(),
               r.source_frames, r.source_fps, a.out.c_str(), r.frames);
  std::fprintf(stderr, "  body %.2f m tall (head to ankles); mapped joints within %.3f mm of the source's\n", height, residual * 1000);
  if (!r.synthetic.empty() || !r.dropout.empty())
    std::fprintf(stderr, "  dropped %zu synthetic and %zu all-zero dropout source frames\n", r.synthetic.size(), r.dropout.size());
  for (size_t i = 0; i < r.frozen.size(); ++i)
    std::fprintf(stderr, "  frozen stretch: source frames %d-%d (output frames %d-%d)\n", r.frozen_source[i].first, r.frozen_source[i].last,
                 r.frozen[i].first, r.frozen[i].last);
  nlohmann::json m = {{"command", "convert"}, {"import", r.to_json()}, {"body_height_m", height}, {"worst_mapped_residual_m", residual}};
  m["timings_s"] = {{"import", std::chrono::duration<double>(t1 - t0).count()}, {"write", std::chrono::duration<double>(t2 - t1).count()}};
  write_metrics(o, m);
}

struct DatasetArgs {
  std::vector<std::string> data;
  std::string out, skeleton, split = "trials";
};

void run_dataset(const DatasetArgs& a, const CommonOptions& o, const std::string& cmdline) {
  apply_common_options(o);
  require_output("--out", a.out, ".h5");
  DatasetOptions d;
  d.data_dirs = a.data.empty() ? std::vector<std::string>{default_data_dir()} : a.data;
  d.out = a.out;
  d.command = cmdline;
  d.amass_skeleton = a.skeleton;
  d.split = parse_split(a.split);
  const DatasetSummary s = build_dataset(d);
  const std::string test = d.split == Split::Disjoint ? " (" + std::to_string(s.test_trials) + " of them test)" : "";
  std::fprintf(stderr,
               "nrmf dataset: %d trials (%d train, %d held out%s), %ld frames at 30 fps, %ld train / %ld held-out "
               "states -> %s in %.1f s\n",
               s.trials, s.train_trials, s.validation_trials, test.c_str(), s.frames, s.train_states, s.validation_states, a.out.c_str(),
               s.seconds);
  write_metrics(o, {{"command", "dataset"},
                    {"trials", s.trials},
                    {"train_trials", s.train_trials},
                    {"split", a.split},
                    {"validation_trials", s.validation_trials},
                    {"test_trials", s.test_trials},
                    {"frames", s.frames},
                    {"train_states", s.train_states},
                    {"validation_states", s.validation_states},
                    {"test_states", s.test_states},
                    {"timings_s", {{"total", s.seconds}}}});
}

}  // namespace

void register_convert(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<ConvertArgs>();
  CLI::App* c = app.add_subcommand(
      "convert", "Convert a CMU, Bandai Namco or canonical BVH, or an AMASS .npz, to the canonical 22-joint body at 30 fps");
  c->add_option("--in", a->in, "Source BVH (CMU, Bandai, canonical) or AMASS .npz; or a folder/glob (then --out is a folder)")->required();
  c->add_option("--out", a->out, "Canonical BVH to write")->required();
  c->add_option("--skeleton", a->skeleton, "Body of an AMASS .npz: BODY.bvh or SMPL_MODEL.npz (J_regressor, v_template, shapedirs)");
  add_map_option(c, a->map);
  add_input_frame_options(c, a->frame);
  c->add_option("--joints", a->joints, "Also write joint positions (T,22,3) as .npy (a folder in batch runs)");
  c->add_option("--npz", a->npz, "Also write the motion as an AMASS-style .npz (root_orient, pose_body, trans; a folder in batch runs)");
  c->add_flag("--force", a->force, "Batch runs: redo inputs whose output exists");
  add_common_options(c, o);
  c->callback([a, &o] {
    if (!is_batch_input(a->in)) return run_convert(*a, o);
    if (!a->joints.empty()) std::filesystem::create_directories(a->joints);
    if (!a->npz.empty()) std::filesystem::create_directories(a->npz);
    run_batch("convert", a->in, a->out, {".bvh", ".npz"}, ".bvh", a->force, o,
              [a](const std::string& in, const std::string& out, const CommonOptions& each) {
                ConvertArgs b = *a;
                b.in = in, b.out = out;
                if (!a->joints.empty()) b.joints = a->joints + "/" + stem_of(in) + ".npy";
                if (!a->npz.empty()) b.npz = a->npz + "/" + stem_of(in) + ".npz";
                run_convert(b, each);
              });
  });
}

void register_dataset(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<DatasetArgs>();
  CLI::App* c = app.add_subcommand("dataset", "Build the HDF5 data set of canonical motions and states, split into parts");
  c->add_option("--data", a->data, "Data directories (default: $NRMF_DATA or ../shared/data)");
  c->add_option("--split", a->split,
                "trials: every eighth trial of each folder is validation; disjoint: whole subjects and styles are the test part, "
                "every eighth other trial the tuning part (docs/dataset.md)")
      ->check(CLI::IsMember({"trials", "disjoint"}))
      ->capture_default_str();
  c->add_option("--out", a->out, "HDF5 file to write")->required();
  c->add_option("--skeleton", a->skeleton,
                "Body of AMASS .npz files in the data (BODY.bvh or SMPL_MODEL.npz); without it only .bvh are read");
  add_common_options(c, o);
  c->callback([a, &o] {
    std::string cmd = "nrmf dataset";
    for (const auto& d : a->data) cmd += " --data " + d;
    run_dataset(*a, o, cmd + " --split " + a->split + " --out " + a->out);
  });
}

}  // namespace nrmf::cli
