// The `nrmf` command contract (DESIGN §4): exit codes, one-line errors, no partial outputs,
// --help for every command, and a real conversion end to end.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <random>
#include <sstream>
#include <sys/wait.h>

#include "host/import/import.hpp"
#include "host/io/bvh.hpp"
#include "host/io/camera.hpp"
#include "host/io/npy.hpp"
#include "host/tto/scene.hpp"
#include "kernels/parallel/cluster.hpp"
#include "host/io/scene_sdf.hpp"
#include "host/io/npz.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/motion.hpp"
#include "host/motion/motion_formats.hpp"
#include "host/motion/states.hpp"
#include "host/io/hdf5_file.hpp"
#include "host/motion/synthetic.hpp"
#include "host/model/model.hpp"
#include "host/tto/fit2d.hpp"
#include "host/tto/grounding.hpp"
#include "cli_support.hpp"
#include "host/import/smpl_model.hpp"
#include "smpl_fixture.hpp"
#include "test_support.hpp"

using namespace nrmf;
using namespace nrmf::test;
namespace fs = std::filesystem;

TEST(Cli, HelpForEveryCommand) {
  EXPECT_EQ(run("--help").code, 0);
  for (const char* c : {"info", "convert", "dataset", "demo", "check", "train", "score", "project", "denoise", "inbetween", "generate",
                        "fit2d", "view", "benchmark denoise", "benchmark fit2d", "benchmark inbetween"}) {
    const Result r = run(std::string(c) + " --help");
    EXPECT_EQ(r.code, 0) << c;
    EXPECT_NE(r.out.find("--metrics-out"), std::string::npos) << c;
  }
}

TEST(Cli, UsageErrorsExitTwo) {
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("convert --out x.bvh").code, 2);
  EXPECT_EQ(run("no-such-command").code, 2);
  EXPECT_EQ(run("info --backend metal").code, 2);
  const Result bad = run("denoise --in x.npy --out y.npy --priors pose,posture");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("unknown prior 'posture'"), std::string::npos) << bad.err;
  // Every missing required flag is named, not only the first.
  const Result missing = run("fit2d");
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("missing --keypoints, --camera, --out"), std::string::npos) << missing.err;
  EXPECT_EQ(run("generate --count -3 --out g.npy").code, 2);
  EXPECT_EQ(run("generate --frames 1 --out g.npy").code, 2);
  // The sampler is checked before anything loads, and Langevin needs the model's trajectory field.
  const Result sampler = run("generate --sampler gibbs --out " + (test::scratch("cli_sampler") / "g.npy").string());
  EXPECT_EQ(sampler.code, 1);
  EXPECT_NE(sampler.err.find("--sampler must be integrator, langevin or score, not 'gibbs'"), std::string::npos) << sampler.err;
  EXPECT_EQ(run("train --steps 0 --out m.h5").code, 2);
  // Training noise settings out of range are refused with a one-line error naming the option.
  for (const auto& [args, message] :
       std::vector<std::pair<std::string, std::string>>{{"--motion-scales 1,-2", "--motion-scales: every scale must be a positive number"},
                                                        {"--max-joint-speed -1", "--max-joint-speed must be a non-negative number"},
                                                        {"--theta-jitter nan", "--theta-jitter must be a non-negative number"}}) {
    const Result refused = run("train " + args + " --out m.h5");
    EXPECT_EQ(refused.code, 1) << args;
    EXPECT_NE(refused.err.find(message), std::string::npos) << refused.err;
  }
  // An output name of another format than the command writes there is refused before any work.
  const fs::path dir = test::scratch("cli_usage");
  const std::string walk = (dir / "walk.bvh").string();
  bvh::write(to_bvh(synthetic_walk(40)), walk);
  for (const std::string& cmd :
       {"inbetween --in " + walk + " --gap 10:20 --out " + (dir / "x.npy").string(),
        "inbetween --in " + walk + " --gap 10:20 --out " + (dir / "x.bvh").string() + " --joints " + (dir / "j.bvh").string(),
        "convert --in " + walk + " --out " + (dir / "x.npy").string(), "score --in " + walk + " --out " + (dir / "x.bvh").string(),
        "project --in " + walk + " --out " + (dir / "x.npy").string(), "denoise --in x.npy --out " + (dir / "x.npz").string(),
        "convert --in " + walk + " --out " + (dir / "x.bvh").string() + " --metrics-out " + (dir / "m.csv").string()}) {
    const Result r = run(cmd);
    EXPECT_EQ(r.code, 2) << cmd;
    EXPECT_NE(r.err.find("but this command writes"), std::string::npos) << cmd << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "x.bvh"));
  EXPECT_FALSE(fs::exists(dir / "x.npy"));
  EXPECT_EQ(run("convert --in " + walk + " --out " + (dir / "X.BVH").string()).code, 0) << "the extension's case does not matter";
  fs::remove_all(dir);
}

TEST(Cli, InfoListsBackends) {
  const Result r = run("info");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("cpu"), std::string::npos);
  EXPECT_NE(r.out.find("model:"), std::string::npos);
  EXPECT_NE(r.out.find("rotation prior: 21 joints, with their correlations"), std::string::npos) << "the shipped model's prior";
  EXPECT_NE(r.out.find("motion library: 915 clips"), std::string::npos) << "the shipped model's library";
  const fs::path dir = test::scratch("cli_info_data");
  // A broken motion library is reported, not fatal.
  {
    fs::copy_file(NRMF_SOURCE_DIR "/models/nrmf.h5", dir / "m.h5");
    h5::File h = h5::File::open_rw((dir / "m.h5").string());
    h.set_attr("/motion_library", "unit", -1.0);
  }
  const Result broken = run("info --model " + (dir / "m.h5").string());
  EXPECT_EQ(broken.code, 0);
  EXPECT_NE(broken.out.find("motion library: unusable ("), std::string::npos) << broken.out;
  // A data folder that exists but holds no motion is not "present".
  fs::create_directories(dir / "empty" / "sub");
  EXPECT_NE(run("info", "NRMF_DATA=" + (dir / "empty").string() + " ").out.find("(empty: no .bvh or .npz files)"), std::string::npos);
  bvh::write(to_bvh(synthetic_walk(10)), (dir / "empty" / "sub" / "w.bvh").string());
  EXPECT_NE(run("info", "NRMF_DATA=" + (dir / "empty").string() + " ").out.find("(1 BVH file)"), std::string::npos);
  fs::remove_all(dir);
}

// `nrmf bench` with a small grid: the table, the JSON's cells and parity, and its input errors.
TEST(Cli, BenchComparesBackendsWithParity) {
  const fs::path dir = scratch("cli_bench");
  const std::string json = (dir / "bench.json").string();
  const Result r = run("bench --backend s cpu,eigen --batches 1,33 --ops values,gradients --min-time 0 --json " + json);
  EXPECT_EQ(r.code, 2) << "a misspelt flag is a usage error";
  const Result ok = run("bench --backends cpu,eigen --batches 1,33 --ops values,gradients --min-time 0 --json " + json);
  ASSERT_EQ(ok.code, 0) << ok.err;
  EXPECT_NE(ok.out.find("parity against the CPU reference holds everywhere"), std::string::npos) << ok.out;
  const auto j = nlohmann::json::parse(io::read_file(json));
  ASSERT_EQ(j["cells"].size(), 2u * 2 * 2);
  for (const auto& c : j["cells"]) {
    EXPECT_TRUE(c["parity_ok"].get<bool>());
    EXPECT_LT(c["parity"].get<double>(), 1e-4);
  }
  EXPECT_NE(j["command"].get<std::string>().find("--batches 1,33"), std::string::npos);
  fs::remove(json);
  const Result bad = run("bench --batches 0 --json " + json);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("--batches: 0 is not a batch size"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(json));
  const Result no_traj = run("bench --field trajectory --model " + std::string(NRMF_SOURCE_DIR) + "/tests/data/no_such.h5");
  EXPECT_EQ(no_traj.code, 1);
}

TEST(Cli, MalformedInputsExitOneAndLeaveNoOutput) {
  const fs::path dir = test::scratch("cli_bad");
  const Motion m = synthetic_walk(10);
  const std::string good = bvh::format(to_bvh(m));
  write_text(dir / "truncated.bvh", good.substr(0, good.size() * 2 / 3));
  // One value fewer on the third motion line.
  std::string short_line = good;
  size_t pos = short_line.find("Frame Time:");
  for (int i = 0; i < 3; ++i) pos = short_line.find('\n', pos + 1);
  short_line.erase(short_line.find(' ', pos + 1), short_line.find(' ', short_line.find(' ', pos + 1) + 1) - short_line.find(' ', pos + 1));
  write_text(dir / "channels.bvh", short_line);
  write_text(dir / "garbage.npy", "\x93NUMPY\x01\x00\x10\x00{'descr': bogus}");
  // npy::format refuses NaN, so the file is patched: the second value's bytes become a NaN.
  std::string nan_file = npy::format(npy::Array{{2}, {1.0, 2.0}});
  const float nan_value = std::nanf("");
  nan_file.replace(nan_file.size() - 4, 4, reinterpret_cast<const char*>(&nan_value), 4);
  write_text(dir / "nan.npy", nan_file);

  expect_input_error("convert --in " + (dir / "truncated.bvh").string() + " --out " + (dir / "o1.bvh").string(), dir / "o1.bvh");
  expect_input_error(
      "convert --in " + (dir / "channels.bvh").string() + " --out " + (dir / "o2.bvh").string() + " --joints " + (dir / "o2.npy").string(),
      dir / "o2.bvh");
  EXPECT_FALSE(fs::exists(dir / "o2.npy"));
  expect_input_error("convert --in " + (dir / "missing.bvh").string() + " --out " + (dir / "o3.bvh").string(), dir / "o3.bvh");
  expect_input_error("check --in " + (dir / "garbage.npy").string() + " --metrics-out " + (dir / "m.json").string(), dir / "m.json");
  expect_input_error("check --in " + (dir / "nan.npy").string(), dir / "nothing");
  expect_input_error("convert --in " + (dir / "truncated.bvh").string() + " --out /nonexistent/dir/o.bvh", dir / "o4.bvh");
  fs::remove_all(dir);
}

TEST(Cli, ConvertWritesCanonicalBvhJointsAndMetrics) {
  const std::string path = test::data_file("bandai_namco/dataset-2_run_normal_001.bvh");
  NRMF_REQUIRE_DATA(path);
  const fs::path dir = test::scratch("cli_convert");
  const Result r = run("convert --in " + path + " --out " + (dir / "c.bvh").string() + " --joints " + (dir / "j.npy").string() +
                       " --metrics-out " + (dir / "m.json").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const bvh::File f = bvh::read((dir / "c.bvh").string());
  EXPECT_EQ(f.joints[0].name, "pelvis");
  EXPECT_NEAR(f.frame_time, 1.0 / 30, 1e-9);
  const npy::Array j = npy::read((dir / "j.npy").string());
  npy::require_shape(j, {f.frames, 22, 3}, "j.npy");
  EXPECT_NE(io::read_file((dir / "m.json").string()).find("\"profile\": \"bandai\""), std::string::npos);
  fs::remove_all(dir);
}

TEST(Cli, DemoWritesReport) {
  const fs::path dir = test::scratch("cli_demo");
  const Result r = run("demo --out " + (dir / "report").string());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"index.html", "metrics.json", "motion.bvh", "joints.npy", "noisy.npy", "denoised.bvh", "inbetween.bvh", "fit2d.bvh",
                        "keypoints.npy", "camera.json", "init.npy", "view_denoise.html", "view_inbetween.html", "view_fit2d.html",
                        "denoise_error.svg", "denoise_joints.svg", "fields.svg", "inbetween_error.svg", "fit2d_error.svg"})
    EXPECT_TRUE(fs::exists(dir / "report" / f)) << f;
  // The numbers of the report: every task improves on its corrupted input.
  const auto m = nlohmann::json::parse(io::read_file((dir / "report" / "metrics.json").string()));
  // By default the demo's motion is the real walk shipped in examples/motion: 380 frames at 120 fps.
  EXPECT_NE(m["motion"]["source"].get<std::string>().find("07_07"), std::string::npos);
  EXPECT_EQ(m["motion"]["frames"], 95);
  EXPECT_LT(m["denoise"]["denoised"]["mpjpe_mm"].get<double>(), 0.6 * m["denoise"]["noisy"]["mpjpe_mm"].get<double>());
  EXPECT_LT(m["fit2d"]["fitted"]["mpjpe_mm"].get<double>(), 0.6 * m["fit2d"]["init"]["mpjpe_mm"].get<double>());
  EXPECT_LT(m["fit2d"]["fitted"]["acc_error_m_s2"].get<double>(), 0.4 * m["fit2d"]["init"]["acc_error_m_s2"].get<double>());
  // The files it names are the ones a user can feed back to the commands, here with --report.
  const Result again = run("denoise --backend cpu --in " + (dir / "report" / "noisy.npy").string() + " --out " +
                           (dir / "clean.npy").string() + " --report " + (dir / "task").string());
  EXPECT_EQ(again.code, 0) << again.err;
  for (const char* f : {"view.html", "change.svg", "fields.svg"}) EXPECT_TRUE(fs::exists(dir / "task" / f)) << f;
  EXPECT_NE(io::read_file((dir / "report" / "index.html").string()).find("<iframe src=\"view_denoise.html\""), std::string::npos);
  // In a browser the report's viewer draws the skeletons and moves them (the README's done-when).
  if (have_program("chromium")) {
    const auto st = viewer_selftest(dir / "report" / "view_denoise.html");
    ASSERT_FALSE(st.is_null());
    EXPECT_EQ(st["tracks"], 3);
    EXPECT_GT(st["drawn_center_pixels"].get<int>(), 500);
    EXPECT_GT(st["changed_pixels"].get<int>(), 200);
    EXPECT_EQ(st["inside_follow"], st["frames"]) << "the walk leaves the canvas";
    const auto gap = viewer_selftest(dir / "report" / "view_inbetween.html");
    ASSERT_FALSE(gap.is_null());
    EXPECT_EQ(gap["timeline_bands"], 1);
    EXPECT_GT(gap["mark_pixels"].get<int>(), 100) << "the gap is not marked";
    const auto fit = viewer_selftest(dir / "report" / "view_fit2d.html");
    ASSERT_FALSE(fit.is_null());
    EXPECT_GT(fit["camera_pixels"].get<int>(), 50) << "no keypoints in the camera inset";
  } else if (std::getenv("CI")) {
    ADD_FAILURE() << "chromium is not installed";
  }
  EXPECT_NE(r.out.find("index.html"), std::string::npos);
  // The report's commands run as printed from the folder the demo ran in (here the test's).
  ASSERT_EQ(m["reproduce"].size(), 3u);
  for (const auto& c : m["reproduce"]) {
    std::string cmd = c.get<std::string>();
    const size_t out = cmd.rfind(" --out ");
    ASSERT_NE(out, std::string::npos) << cmd;
    cmd = cmd.substr(0, out) + " --backend cpu --out " + (dir / fs::path(cmd.substr(out + 7)).filename()).string();
    EXPECT_EQ(run_program(cmd).code, 0) << cmd;
  }
  EXPECT_TRUE(fs::exists(dir / "clean.npy") && fs::exists(dir / "filled.bvh") && fs::exists(dir / "fit.npy"));
  fs::remove_all(dir);
}

TEST(Cli, DemoGeneratesItsMotionWhenAsked) {
  const fs::path dir = test::scratch("cli_demo_generate");
  const Result r = run("demo --backend cpu --generate --frames 60 --out " + (dir / "report").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto m = nlohmann::json::parse(io::read_file((dir / "report" / "metrics.json").string()));
  EXPECT_NE(m["motion"]["source"].get<std::string>().find("generated"), std::string::npos);
  EXPECT_EQ(m["motion"]["frames"], 60);
  EXPECT_EQ(run("demo --frames 60 --out " + (dir / "x").string()).code, 2) << "--frames belongs to --generate";
  EXPECT_EQ(run("demo --generate --in a.bvh --out " + (dir / "x").string()).code, 2);
  EXPECT_FALSE(fs::exists(dir / "x"));
  fs::remove_all(dir);
}

TEST(Cli, TrainsATinyModelAndScoresWithIt) {
  // Training in CI runs on a tiny data set: two synthetic walks, a few hundred samples, 20 steps.
  const fs::path dir = test::scratch("cli_train");
  fs::create_directories(dir / "data");
  for (int i = 0; i < 2; ++i) {
    Motion m = synthetic_walk(40 + 10 * i);
    bvh::write(to_bvh(m), (dir / "data" / ("walk" + std::to_string(i) + ".bvh")).string());
  }
  const std::string model = (dir / "m.h5").string();
  Result r = run("train --data " + (dir / "data").string() + " --out " + model +
                 " --samples 400 --steps 20 --batch 64 --motion-scales 0.5,8 --metrics-out " + (dir / "train.json").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(model));
  EXPECT_FALSE(fs::exists(model + ".pose.ckpt.h5")) << "checkpoints are removed once the model is written";
  EXPECT_NE(io::read_file((dir / "train.json").string()).find("target_queries_per_second"), std::string::npos);
  // The model carries its training trials' joints as the motion library.
  const Model trained = load_model(model);
  // The noise scales given are the ones trained with, and the command says so.
  EXPECT_EQ(trained.provenance["noise"]["motion_scales"], nlohmann::json({0.5, 8.0}));
  EXPECT_NE(trained.provenance["command"].get<std::string>().find("--motion-scales 0.5,8"), std::string::npos);
  // And a trajectory field trained for as many steps as the fields (--trajectory-steps' default).
  EXPECT_EQ(trained.trajectory.length, 21);
  EXPECT_EQ(trained.provenance["trajectory_field"]["steps"].get<int>(), 20);
  EXPECT_EQ(trained.provenance["trajectory_field"]["windows"].get<long>(), 2 * ((40 - 20) + (50 - 20)));
  ASSERT_TRUE(trained.motion_library);
  ASSERT_EQ(trained.motion_library->clips(), 2);
  EXPECT_EQ(trained.motion_library->frames(0) + trained.motion_library->frames(1), 90);

  const std::string walk = (dir / "data" / "walk0.bvh").string();
  r = run("score --in " + walk + " --out " + (dir / "s.csv").string() + " --model " + model);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string csv = io::read_file((dir / "s.csv").string());
  EXPECT_EQ(csv.rfind("frame,pose,velocity,acceleration\n", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 41);  // header + 40 frames
  // The last frame has no forward-difference velocity or acceleration.
  EXPECT_NE(csv.find("\n39,"), std::string::npos);
  EXPECT_EQ(csv.substr(csv.size() - 3), ",,\n");

  expect_input_error("score --in " + walk + " --out " + (dir / "s2.csv").string() + " --model " + (dir / "none.h5").string(),
                     dir / "s2.csv");
  expect_input_error("score --in " + walk + " --out " + (dir / "s3.csv").string() + " --model " + walk, dir / "s3.csv");
  fs::remove_all(dir);
}

// --oracle-coverage: the validation trial's states join the data, and the
// model says so; without it they stay out. Trial 3 of a folder is validation (k % 8 == 3).
TEST(Cli, OracleCoverageTrainsOnTheValidationTrialsToo) {
  const fs::path dir = test::scratch("cli_oracle");
  fs::create_directories(dir / "data");
  for (int i = 0; i < 4; ++i)
    bvh::write(to_bvh(synthetic_walk(30 + 10 * i)), (dir / "data" / ("walk" + std::to_string(i) + ".bvh")).string());
  long states[2] = {0, 0}, library_frames[2] = {0, 0};
  for (int oracle = 0; oracle < 2; ++oracle) {
    const std::string json = (dir / ("train" + std::to_string(oracle) + ".json")).string();
    const Result r = run("train --data " + (dir / "data").string() + " --out " + (dir / "m.h5").string() +
                         " --samples 200 --steps 5 --batch 64 --metrics-out " + json + (oracle ? " --oracle-coverage" : ""));
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(io::read_file(json));
    states[oracle] = j["provenance"]["train_states"].get<long>();
    library_frames[oracle] = j["provenance"]["motion_library"]["frames"].get<long>();
    EXPECT_EQ(j["provenance"]["oracle_coverage"].get<bool>(), oracle == 1);
    EXPECT_EQ(j["provenance"]["command"].get<std::string>().find("--oracle-coverage") != std::string::npos, oracle == 1);
  }
  // walk3 (60 frames) is the validation trial: its 58 states (t + 2 < 60) join.
  EXPECT_EQ(states[1] - states[0], 58);
  EXPECT_EQ(library_frames[1] - library_frames[0], 60) << "the motion library holds the validation trial too";
  fs::remove_all(dir);
}

// --task-states: the mined states join every field's samples, the provenance and the
// command name the file, and a malformed file is an input error before any training.
TEST(Cli, TaskStatesJoinEveryFieldsSamples) {
  const fs::path dir = test::scratch("cli_task_states");
  fs::create_directories(dir / "data");
  const Motion walk = synthetic_walk(40);
  bvh::write(to_bvh(walk), (dir / "data" / "walk.bvh").string());
  const MotionStates st = compute_states(walk);
  const long n = 12;
  std::vector<double> q, w, a;
  for (long i = 0; i < n * 21; ++i) {
    q.insert(q.end(), {st.theta[i].w, st.theta[i].x, st.theta[i].y, st.theta[i].z});
    // Three times the walk's speed: off the data, so the targets are not all zero.
    for (int k = 0; k < 3; ++k) w.push_back(3.0 * st.omega[i][k]), a.push_back(st.acc[i][k]);
  }
  const std::string mined = (dir / "mined.h5").string();
  {
    h5::File h = h5::File::create(mined);
    h.write("/theta", q, {n, 21, 4});
    h.write("/omega", w, {n, 21, 3});
    h.write("/acc", a, {n, 21, 3});
  }
  const std::string json = (dir / "train.json").string();
  Result r = run("train --data " + (dir / "data").string() + " --out " + (dir / "m.h5").string() +
                 " --samples 200 --steps 5 --batch 64 --task-states " + mined + " --metrics-out " + json);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(io::read_file(json));
  EXPECT_EQ(j["provenance"]["task_states"]["states"].get<long>(), n);
  EXPECT_NE(j["provenance"]["command"].get<std::string>().find("--task-states " + mined), std::string::npos);
  for (const char* f : {"pose", "velocity", "acceleration"}) EXPECT_EQ(j["provenance"]["fields"][f]["samples"].get<long>(), 200 + n) << f;
  // --task-state-fields: only the fields named train on them; the others keep the plain samples.
  r = run("train --data " + (dir / "data").string() + " --out " + (dir / "m.h5").string() +
          " --samples 200 --steps 5 --batch 64 --task-states " + mined + " --task-state-fields velocity,acceleration --metrics-out " +
          json);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j2 = nlohmann::json::parse(io::read_file(json));
  EXPECT_EQ(j2["provenance"]["fields"]["pose"]["samples"].get<long>(), 200);
  EXPECT_EQ(j2["provenance"]["fields"]["velocity"]["task_states"].get<long>(), n);
  EXPECT_NE(j2["provenance"]["command"].get<std::string>().find("--task-state-fields velocity,acceleration"), std::string::npos);
  EXPECT_EQ(run("train --data " + (dir / "data").string() + " --out " + (dir / "m3.h5").string() + " --task-states " + mined +
                " --task-state-fields twist")
                .code,
            1);
  EXPECT_FALSE(fs::exists(dir / "m3.h5"));
  {
    h5::File h = h5::File::create(mined);
    h.write("/theta", q, {n, 21, 4});
    h.write("/omega", w, {n, 21, 3});
  }
  expect_input_error("train --data " + (dir / "data").string() + " --out " + (dir / "m2.h5").string() +
                         " --samples 200 --steps 5 --batch 64 --task-states " + mined,
                     dir / "m2.h5");
  fs::remove_all(dir);
}

// generate --from: each motion continues a frame of a real motion (its first frame is that frame's
// pose, its root starts above that frame's root and then follows the feet on the floor), and motions
// spread over the clip; a one-frame start is an input error.
TEST(Cli, GenerateContinuesARealMotion) {
  const fs::path dir = test::scratch("cli_generate_from");
  const Motion walk = synthetic_walk(40);
  bvh::write(to_bvh(walk), (dir / "walk.bvh").string());
  const Result r = run("generate --from " + (dir / "walk.bvh").string() + " --count 2 --frames 20 --out " + (dir / "g.npy").string() +
                       " --bvh-prefix " + (dir / "g").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const Motion in = import_file((dir / "walk.bvh").string()).motion;
  for (int k = 0; k < 2; ++k) {
    const Motion g = import_file((dir / ("g" + std::to_string(k) + ".bvh")).string()).motion;
    const int t = k * (in.frames - 2) / 2;
    double worst = 0;
    for (int j = 0; j < in.joints(); ++j) worst = std::max(worst, so3::geodesic_distance(g.rotation(0, j), in.rotation(t, j)));
    EXPECT_LT(worst, 1e-3) << "motion " << k << " does not start at frame " << t;
    EXPECT_LT(std::hypot(g.root[0].x() - in.root[size_t(t)].x(), g.root[0].z() - in.root[size_t(t)].z()), 1e-3);
    const auto P = g.joint_positions();
    for (int f = 0; f < g.frames; ++f) {
      const Eigen::Vector3d* p = &P[size_t(f) * 22];
      EXPECT_NEAR(std::min({p[7].y(), p[8].y(), p[10].y(), p[11].y()}), tto::GroundOptions{}.foot_height, 0.03)
          << "frame " << f << " on the floor";
    }
  }
  Motion one = walk;
  one.frames = 1, one.root.resize(1), one.local.resize(size_t(one.joints()));
  bvh::write(to_bvh(one), (dir / "one.bvh").string());
  expect_input_error("generate --from " + (dir / "one.bvh").string() + " --out " + (dir / "g2.npy").string(), dir / "g2.npy");
  fs::remove_all(dir);
}

namespace {

// Joints with N(0, 4 cm) on every coordinate.
npy::Array noisy_joints(const npy::Array& clean, unsigned seed) {
  npy::Array noisy = clean;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 0.04);
  for (auto& v : noisy.data) v += n(rng);
  return noisy;
}

}  // namespace

TEST(Cli, DenoiseCleansNoisyJoints) {
  const fs::path dir = test::scratch("cli_denoise");
  const npy::Array clean = positions_array(synthetic_walk(60));
  const npy::Array noisy = noisy_joints(clean, 3);
  npy::write(noisy, (dir / "noisy.npy").string());
  const Result r = run("denoise --in " + (dir / "noisy.npy").string() + " --out " + (dir / "clean.npy").string() + " --bvh " +
                       (dir / "clean.bvh").string() + " --metrics-out " + (dir / "m.json").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const npy::Array out = npy::read((dir / "clean.npy").string());
  npy::require_shape(out, {60, 22, 3}, "clean.npy");
  auto mpjpe = [&](const npy::Array& a) {
    double s = 0;
    for (size_t i = 0; i < a.data.size(); i += 3)
      s += std::sqrt(std::pow(a.data[i] - clean.data[i], 2) + std::pow(a.data[i + 1] - clean.data[i + 1], 2) +
                     std::pow(a.data[i + 2] - clean.data[i + 2], 2));
    return s / double(a.data.size() / 3);
  };
  // The default's window denoiser learned captured motion; this synthetic walk is not that, and it
  // does worse on it than on captures (33.0 mm, against 26.6 without it and 23.1 with the window
  // Gaussian alone; on the disjoint test part's captures it gains 0.56 mm), so the bound here is
  // the CLI's, not the prior's: well below the noise.
  EXPECT_LT(mpjpe(out), 0.6 * mpjpe(noisy)) << mpjpe(noisy) << " -> " << mpjpe(out);
  EXPECT_TRUE(fs::exists(dir / "clean.bvh"));
  EXPECT_NE(io::read_file((dir / "m.json").string()).find("stage2"), std::string::npos);
  // A wrong shape is an input error and leaves nothing behind.
  npy::write(npy::Array{{10, 21, 3}, std::vector<double>(630, 0.0)}, (dir / "bad.npy").string());
  expect_input_error("denoise --in " + (dir / "bad.npy").string() + " --out " + (dir / "o.npy").string(), dir / "o.npy");
  fs::remove_all(dir);
}

// --scene: a box placed where the noisy clip's arms pass keeps the denoised body out of
// it; without the scene the same run goes inside. A scene file that is not PROX's format is an
// input error that leaves nothing behind.
TEST(Cli, DenoiseStaysOutOfAScene) {
  const fs::path dir = test::scratch("cli_denoise_scene");
  const Motion walk = synthetic_walk(40);
  const npy::Array clean = positions_array(walk);
  npy::write(noisy_joints(clean, 5), (dir / "noisy.npy").string());
  // A slab just under the lowest foot sphere of the clean walk, raised by 3 cm: the clean feet
  // would dip into it, so the scene pushes the body up.
  double lowest = 1e9;
  for (size_t i = 0; i < clean.data.size(); i += 3) lowest = std::min(lowest, clean.data[i + 1] - 0.1);
  const double top = lowest + 0.13;
  const SceneSdf slab = sample_sdf([&](const Eigen::Vector3d& p) { return p.y() - top; }, Eigen::Vector3d(-3, top - 1, -3),
                                   Eigen::Vector3d(3, top + 2, 3), 16);
  write_scene(slab, (dir / "room.json").string());
  auto deepest = [&](const fs::path& out) {
    const npy::Array a = npy::read(out.string());
    double worst = 0;
    for (size_t t = 0; t < 40; ++t)
      for (const tto::ScenePoint& q : tto::body_scene_points()) {
        std::vector<Eigen::Vector3d> P(22);
        for (int j = 0; j < 22; ++j) P[size_t(j)] = {a.data[(t * 22 + j) * 3], a.data[(t * 22 + j) * 3 + 1], a.data[(t * 22 + j) * 3 + 2]};
        worst = std::min(worst, tto::sphere_clearance(slab, q, P.data()));
      }
    return -worst;
  };
  const std::string base = "denoise --in " + (dir / "noisy.npy").string() + " --threads 1 --out ";
  ASSERT_EQ(run(base + (dir / "plain.npy").string()).code, 0);
  const Result r = run(base + (dir / "scene.npy").string() + " --scene " + (dir / "room.json").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(deepest(dir / "plain.npy"), 0.02);
  EXPECT_LT(deepest(dir / "scene.npy"), 0.005);
  io::write_file_atomic((dir / "bad.json").string(), "{\"min\": [0, 0, 0], \"max\": [1, 1, 1]}");
  expect_input_error(base + (dir / "o.npy").string() + " --scene " + (dir / "bad.json").string(), dir / "o.npy");
  fs::remove_all(dir);
}

// --visibility: the hidden left leg may be NaN in the input, the output is finite everywhere and
// the seen joints are cleaned; a mask of the wrong shape or out of [0, 1] is an input error.
TEST(Cli, DenoiseTakesPartialObservations) {
  const fs::path dir = test::scratch("cli_denoise_partial");
  const npy::Array clean = positions_array(synthetic_walk(40));
  npy::Array noisy = noisy_joints(clean, 4);
  npy::Array vis{{40, 22}, std::vector<double>(40 * 22, 1.0)};
  for (int t = 0; t < 40; ++t)
    for (int j : {1, 4, 7, 10}) {
      vis.data[size_t(t) * 22 + j] = 0;
      for (int c = 0; c < 3; ++c) noisy.data[(size_t(t) * 22 + j) * 3 + c] = std::nan("");
    }
  npy::write(vis, (dir / "vis.npy").string());
  const std::string in = (dir / "noisy.npy").string();
  // npy::format refuses NaN (a writer must not produce it), but a caller's file may hold it: write
  // a placeholder (float32 12345.0 = 0x4640E400) and turn it into NaN bytes.
  npy::Array placeholder = noisy;
  for (auto& v : placeholder.data)
    if (!std::isfinite(v)) v = 12345.0;
  std::string bytes = npy::format(placeholder);
  const char pat[4] = {0x00, char(0xE4), 0x40, 0x46}, nan[4] = {0x00, 0x00, char(0xC0), 0x7F};
  for (size_t p = bytes.find(std::string(pat, 4)); p != std::string::npos; p = bytes.find(std::string(pat, 4), p + 4))
    bytes.replace(p, 4, nan, 4);
  io::write_file_atomic(in, bytes);
  ASSERT_EQ(run("denoise --in " + in + " --out " + (dir / "x.npy").string()).code, 1);  // NaN without a mask is refused
  const Result r = run("denoise --in " + in + " --visibility " + (dir / "vis.npy").string() + " --out " + (dir / "clean.npy").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const npy::Array out = npy::read((dir / "clean.npy").string());
  npy::require_finite(out, "clean.npy");
  double seen_in = 0, seen_out = 0;
  for (size_t i = 0; i < vis.data.size(); ++i) {
    if (vis.data[i] == 0) continue;
    for (int c = 0; c < 3; ++c)
      seen_in += std::abs(noisy.data[3 * i + c] - clean.data[3 * i + c]), seen_out += std::abs(out.data[3 * i + c] - clean.data[3 * i + c]);
  }
  EXPECT_LT(seen_out, 0.6 * seen_in);
  npy::write(npy::Array{{40, 21}, std::vector<double>(40 * 21, 1.0)}, (dir / "bad_shape.npy").string());
  expect_input_error("denoise --in " + in + " --visibility " + (dir / "bad_shape.npy").string() + " --out " + (dir / "o.npy").string(),
                     dir / "o.npy");
  vis.data[5] = 1.5;
  npy::write(vis, (dir / "bad_range.npy").string());
  expect_input_error("denoise --in " + in + " --visibility " + (dir / "bad_range.npy").string() + " --out " + (dir / "o.npy").string(),
                     dir / "o.npy");
  fs::remove_all(dir);
}

TEST(Cli, InbetweenFillsTheGapAndKeepsTheRest) {
  const fs::path dir = test::scratch("cli_inbetween");
  Motion m = synthetic_walk(60);
  // Garbage inside the gap: its values must be ignored.
  for (int t = 20; t < 35; ++t) m.root[t] = Eigen::Vector3d(9, 9, 9);
  bvh::write(to_bvh(m), (dir / "in.bvh").string());
  const Motion truth = synthetic_walk(60);
  for (const char* method : {"nrmf", "slerp"}) {
    const std::string out = (dir / (std::string(method) + ".npy")).string();
    const Result r = run(std::string("inbetween --in ") + (dir / "in.bvh").string() + " --gap 20:35 --method " + method + " --out " +
                         (dir / "o.bvh").string() + " --joints " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    const npy::Array j = npy::read(out);
    npy::require_shape(j, {60, 22, 3}, out);
    const auto P = truth.joint_positions();
    double kept = 0, gap = 0;
    for (int t = 0; t < 60; ++t)
      for (int i = 0; i < 22; ++i) {
        const size_t k = size_t(t) * 22 + i;
        const double e = (Eigen::Vector3d(j.data[3 * k], j.data[3 * k + 1], j.data[3 * k + 2]) - P[k]).norm();
        (t >= 20 && t < 35 ? gap : kept) = std::max(t >= 20 && t < 35 ? gap : kept, e);
      }
    EXPECT_LT(kept, 1e-5) << method << ": known frames must be kept";
    EXPECT_LT(gap, 0.5) << method << ": the gap is filled near the true walk, not from the garbage";
  }
  expect_input_error("inbetween --in " + (dir / "in.bvh").string() + " --gap 0:5 --out " + (dir / "x.bvh").string(), dir / "x.bvh");
  expect_input_error("inbetween --in " + (dir / "in.bvh").string() + " --gap 5 --out " + (dir / "x.bvh").string(), dir / "x.bvh");
  fs::remove_all(dir);
}

// --library: a folder holding the true motion (turned and moved, so the match is not a copy of
// the input file) fills the gap far closer than without any; a library that holds no motion, one
// with `library` left out of --priors, or a baseline method with one, is a clear input error.
TEST(Cli, InbetweenWithAMotionLibraryFollowsItsNearestWindow) {
  const fs::path dir = test::scratch("cli_inbetween_library");
  Motion m = synthetic_walk(60);
  const Motion truth = m;
  for (int t = 20; t < 35; ++t) m.root[t] = Eigen::Vector3d(9, 9, 9);
  bvh::write(to_bvh(m), (dir / "in.bvh").string());
  fs::create_directories(dir / "lib");
  Motion moved = truth;
  const Quatd turn = so3::exp_quat(Eigen::Vector3d(0, 0.8, 0));
  for (int t = 0; t < moved.frames; ++t) {
    moved.root[t] = so3::act(turn, truth.root[t]) + Eigen::Vector3d(2, 0, 1);
    moved.rotation(t, 0) = turn * truth.rotation(t, 0);
  }
  bvh::write(to_bvh(moved), (dir / "lib" / "walk.bvh").string());
  const auto P = truth.joint_positions();
  auto gap_error = [&](const std::string& extra) {
    const std::string out = (dir / "o.npy").string();
    const Result r =
        run("inbetween --in " + (dir / "in.bvh").string() + " --gap 20:35 --out " + (dir / "o.bvh").string() + " --joints " + out + extra);
    EXPECT_EQ(r.code, 0) << r.err;
    const npy::Array j = npy::read(out);
    double e = 0;
    for (int t = 20; t < 35; ++t)
      for (int i = 0; i < 22; ++i) {
        const size_t k = size_t(t) * 22 + i;
        e += (Eigen::Vector3d(j.data[3 * k], j.data[3 * k + 1], j.data[3 * k + 2]) - P[k]).norm() / (15 * 22);
      }
    return e;
  };
  const double with = gap_error(" --library " + (dir / "lib").string() + " --library-k 1"),
               without = gap_error(" --priors pose,velocity,acceleration");
  EXPECT_LT(with, 0.5 * without) << with << " m with the library, " << without << " m without";
  expect_input_error("inbetween --in " + (dir / "in.bvh").string() + " --gap 20:35 --priors pose --library " + (dir / "lib").string() +
                         " --out " + (dir / "x.bvh").string(),
                     dir / "x.bvh");
  fs::create_directories(dir / "empty");
  expect_input_error("inbetween --in " + (dir / "in.bvh").string() + " --gap 20:35 --library " + (dir / "empty").string() + " --out " +
                         (dir / "x.bvh").string(),
                     dir / "x.bvh");
  expect_input_error("inbetween --in " + (dir / "in.bvh").string() + " --gap 20:35 --method slerp --library " + (dir / "lib").string() +
                         " --out " + (dir / "x.bvh").string(),
                     dir / "x.bvh");
  fs::remove_all(dir);
}

TEST(Cli, GenerateRollsOutPlausibleMovingMotions) {
  const fs::path dir = test::scratch("cli_generate");
  const Result r =
      run("generate --frames 40 --count 3 --seed 2 --out " + (dir / "g.npy").string() + " --bvh-prefix " + (dir / "g_").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const npy::Array g = npy::read((dir / "g.npy").string());
  npy::require_shape(g, {3, 40, 22, 3}, "g.npy");
  npy::require_finite(g, "g.npy");
  // Each motion moves (the integrator is not stuck at its start) and differs from the others.
  for (int k = 0; k < 3; ++k) {
    double travel = 0;
    for (int t = 0; t + 1 < 40; ++t)
      for (int i = 0; i < 22 * 3; ++i)
        travel += std::abs(g.data[(size_t(k) * 40 + t + 1) * 66 + i] - g.data[(size_t(k) * 40 + t) * 66 + i]);
    EXPECT_GT(travel, 1.0) << "motion " << k;
  }
  EXPECT_NE(g.data[66 * 40 + 40], g.data[40]);
  EXPECT_TRUE(fs::exists(dir / "g_2.bvh"));
  // The generated poses score as plausible under the pose field.
  ASSERT_EQ(run("score --in " + (dir / "g_0.bvh").string() + " --out " + (dir / "s.csv").string()).code, 0);
  std::istringstream csv(io::read_file((dir / "s.csv").string()));
  std::string line;
  std::getline(csv, line);
  double sum = 0;
  int n = 0;
  while (std::getline(csv, line)) sum += std::stod(line.substr(line.find(',') + 1)), ++n;
  EXPECT_LT(sum / n, 0.05);
  fs::remove_all(dir);
}

TEST(Cli, Fit2dImprovesAJitteryInitialisation) {
  const fs::path dir = test::scratch("cli_fit2d");
  const Motion m = synthetic_walk(60);
  const auto P = m.joint_positions();
  // A frontal camera 6 m down the walking direction: OpenCV axes x = +X, y = -Y, z = -Z.
  Camera cam;
  cam.R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  cam.t = Eigen::Vector3d(0, 1, 6);
  std::ofstream(dir / "cam.json")
      << R"({"fx":1000,"fy":1000,"cx":500,"cy":500,"width":1000,"height":1000,"R":[[1,0,0],[0,-1,0],[0,0,-1]],"t":[0,1,6]})";
  std::mt19937 rng(4);
  std::normal_distribution<double> px(0, 2.0), jit(0, 0.03), depth(0, 0.05);
  npy::Array kp{{60, 22, 3}, {}}, init{{60, 22, 3}, {}};
  for (int t = 0; t < 60; ++t) {
    const double dz = depth(rng);  // a per-frame depth error, as a per-frame regressor makes
    for (int i = 0; i < 22; ++i) {
      const Eigen::Vector3d& X = P[size_t(t) * 22 + i];
      const Eigen::Vector2d uv = cam.project(X);
      kp.data.insert(kp.data.end(), {uv.x() + px(rng), uv.y() + px(rng), (t * 22 + i) % 11 == 0 ? 0.0 : 1.0});
      init.data.insert(init.data.end(), {X.x() + jit(rng), X.y() + jit(rng), X.z() + jit(rng) + dz});
    }
  }
  npy::write(kp, (dir / "kp.npy").string());
  npy::write(init, (dir / "init.npy").string());
  const Result r = run("fit2d --keypoints " + (dir / "kp.npy").string() + " --camera " + (dir / "cam.json").string() + " --init " +
                       (dir / "init.npy").string() + " --out " + (dir / "fit.npy").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const npy::Array fit = npy::read((dir / "fit.npy").string());
  auto mpjpe = [&](const npy::Array& a) {
    double s = 0;
    for (size_t k = 0; k < P.size(); ++k) s += (Eigen::Vector3d(a.data[3 * k], a.data[3 * k + 1], a.data[3 * k + 2]) - P[k]).norm();
    return s / double(P.size());
  };
  EXPECT_LT(mpjpe(fit), 0.8 * mpjpe(init)) << mpjpe(init) << " -> " << mpjpe(fit);
  // From the keypoints alone: the fit reprojects onto them (mean under 8 px; the noise is 2 px)
  // and lands at about the right depth (pelvis within 20 % of its distance to the camera in every
  // frame; the fixed 3 m a start without a depth estimate would use is 50 % off).
  const Result r2 = run("fit2d --keypoints " + (dir / "kp.npy").string() + " --camera " + (dir / "cam.json").string() + " --out " +
                        (dir / "x.npy").string());
  ASSERT_EQ(r2.code, 0) << r2.err;
  const npy::Array alone = npy::read((dir / "x.npy").string());
  double reproj = 0, depth_err = 0;
  long seen = 0;
  for (size_t k = 0; k < P.size(); ++k) {
    const Eigen::Vector3d X(alone.data[3 * k], alone.data[3 * k + 1], alone.data[3 * k + 2]);
    if (kp.data[3 * k + 2] > 0) reproj += (cam.project(X) - Eigen::Vector2d(kp.data[3 * k], kp.data[3 * k + 1])).norm(), ++seen;
    if (k % 22 == 0) depth_err = std::max(depth_err, std::abs(cam.to_camera(X).z() - cam.to_camera(P[k]).z()) / cam.to_camera(P[k]).z());
  }
  EXPECT_LT(reproj / double(seen), 8.0);
  EXPECT_LT(depth_err, 0.2);
  std::fprintf(stderr, "fit2d from 2-D alone: %.1f px, depth error %.3f, MPJPE %.0f mm\n", reproj / double(seen), depth_err,
               1000 * mpjpe(alone));
  std::ofstream(dir / "bad.json") << "{\"fx\": 1}";
  expect_input_error("fit2d --keypoints " + (dir / "kp.npy").string() + " --camera " + (dir / "bad.json").string() + " --init " +
                         (dir / "init.npy").string() + " --out " + (dir / "y.npy").string(),
                     dir / "y.npy");
  fs::remove_all(dir);
}

TEST(Cli, Fit2dTakesTheBodysScaleFromHeightOrBones) {
  // A person 15 % taller than the model's body, seen by keypoints alone: the scale is invisible in
  // 2-D, so without --height the fit keeps the model's body; with it (or --bones) the body matches.
  const fs::path dir = test::scratch("cli_fit2d_scale");
  Motion m = synthetic_walk(60);
  const double tall = 1.15 * load_model(NRMF_SOURCE_DIR "/models/nrmf.h5").skeleton.rest_height();
  m.skeleton = tto::body_with_height(m.skeleton, tall);
  bvh::write(to_bvh(m), (dir / "tall.bvh").string());
  const auto P = m.joint_positions();
  std::ofstream(dir / "cam.json")
      << R"({"fx":1000,"fy":1000,"cx":500,"cy":500,"width":1000,"height":1000,"R":[[1,0,0],[0,-1,0],[0,0,-1]],"t":[0,1,6]})";
  const Camera cam = read_camera((dir / "cam.json").string());
  npy::Array kp{{60, 22, 3}, {}};
  for (const auto& X : P) {
    const Eigen::Vector2d uv = cam.project(X);
    kp.data.insert(kp.data.end(), {uv.x(), uv.y(), 1.0});
  }
  npy::write(kp, (dir / "kp.npy").string());
  const std::string base = "fit2d --backend cpu --keypoints " + (dir / "kp.npy").string() + " --camera " + (dir / "cam.json").string();
  auto fit = [&](const std::string& extra, const std::string& name) {
    const Result r = run(base + extra + " --out " + (dir / (name + ".npy")).string() + " --bvh " + (dir / (name + ".bvh")).string());
    EXPECT_EQ(r.code, 0) << r.err;
    const npy::Array a = npy::read((dir / (name + ".npy")).string());
    double s = 0;
    for (size_t k = 0; k < P.size(); ++k) s += (Eigen::Vector3d(a.data[3 * k], a.data[3 * k + 1], a.data[3 * k + 2]) - P[k]).norm();
    return std::make_pair(s / double(P.size()), import_file((dir / (name + ".bvh")).string()).motion.skeleton.rest_height());
  };
  const auto [plain_err, plain_h] = fit("", "plain");
  const auto [height_err, height_h] = fit(" --height " + std::to_string(tall), "height");
  const auto [bones_err, bones_h] = fit(" --bones " + (dir / "tall.bvh").string(), "bones");
  EXPECT_NEAR(height_h, tall, 1e-3 * tall);
  EXPECT_NEAR(bones_h, tall, 1e-3 * tall);
  EXPECT_LT(plain_h, 0.9 * tall) << "without a scale the model's body stays";
  EXPECT_LT(height_err, 0.7 * plain_err) << plain_err << " -> " << height_err;
  EXPECT_LT(bones_err, 0.7 * plain_err) << plain_err << " -> " << bones_err;
  EXPECT_EQ(run(base + " --height 1.5 --bones " + (dir / "tall.bvh").string() + " --out " + (dir / "z.npy").string()).code, 2);
  EXPECT_EQ(run(base + " --height 9 --out " + (dir / "z.npy").string()).code, 2);
  expect_input_error(base + " --bones " + (dir / "missing.bvh").string() + " --out " + (dir / "z.npy").string(), dir / "z.npy");
  fs::remove_all(dir);
}

// --mesh: the result skinned on an SMPL-family body, one OBJ object per frame, each the vertices
// of the motion the command wrote (its canonical BVH) on the model shaped by --betas.
TEST(Cli, WritesTheResultAsAnSmplMeshPerFrame) {
  const fs::path dir = test::scratch("cli_mesh");
  const Motion m = synthetic_walk(30);
  npy::write(positions_array(m), (dir / "walk.npy").string());
  io::write_file_atomic((dir / "body.npz").string(), npz::format(test::synthetic_smpl_members(24, 4, 10), true));
  const std::string d = dir.string() + "/";
  const Result r = run("denoise --backend cpu --in " + d + "walk.npy --out " + d + "den.npy --bvh " + d + "den.bvh --mesh " + d +
                       "den.obj --body " + d + "body.npz --betas 0.5 -0.3");
  ASSERT_EQ(r.code, 0) << r.err;
  const SmplModel body = read_smpl_model(d + "body.npz");
  const Motion out = import_file(d + "den.bvh").motion;
  const std::vector<Eigen::Vector3d> want = motion_vertices(body, shape_smpl(body, {0.5, -0.3}), out);
  std::ifstream in(d + "den.obj");
  std::vector<Eigen::Vector3d> got;
  int objects = 0, faces = 0;
  for (std::string line; std::getline(in, line);) {
    std::istringstream l(line);
    std::string tag;
    l >> tag;
    if (tag == "o") ++objects;
    if (tag == "f") ++faces;
    if (tag == "v") {
      Eigen::Vector3d v;
      l >> v.x() >> v.y() >> v.z();
      got.push_back(v);
    }
  }
  EXPECT_EQ(objects, m.frames);
  EXPECT_EQ(faces, m.frames * int(body.faces.size() / 3));
  ASSERT_EQ(got.size(), want.size());
  double worst = 0;
  for (size_t i = 0; i < got.size(); ++i) worst = std::max(worst, (got[i] - want[i]).norm());
  EXPECT_LT(worst, 1e-4);  // the BVH's printed angles and the OBJ's six decimals
  // --mesh needs a body model; --body and --betas need --mesh.
  test::expect_input_error("denoise --in " + d + "walk.npy --out " + d + "x.npy --mesh " + d + "x.obj", dir / "x.npy");
  test::expect_input_error("denoise --in " + d + "walk.npy --out " + d + "x.npy --mesh " + d + "x.obj --body " + d + "walk.npy",
                           dir / "x.npy");
  test::expect_input_error("denoise --in " + d + "walk.npy --out " + d + "x.npy --betas 1", dir / "x.npy");
  test::expect_input_error("denoise --in " + d + "walk.npy --out " + d + "x.npy --mesh " + d + "x.ply --body " + d + "body.npz",
                           dir / "x.npy");
}

TEST(Cli, WritesAmassNpzThatConvertReadsBack) {
  const fs::path dir = test::scratch("cli_npz");
  const Motion m = synthetic_walk(40);
  npy::write(positions_array(m), (dir / "walk.npy").string());
  bvh::write(to_bvh(m), (dir / "walk.bvh").string());
  const std::string d = dir.string() + "/";
  ASSERT_EQ(run("denoise --backend cpu --in " + d + "walk.npy --out " + d + "den.npy --bvh " + d + "den.bvh --npz " + d + "den.npz").code,
            0);
  ASSERT_EQ(run("convert --in " + d + "den.npz --skeleton " + d + "den.bvh --out " + d + "back.bvh --joints " + d + "back.npy").code, 0);
  {
    // The archive stores axis-angles: the round trip may move a float32 position by its last bits.
    const auto den = npy::read(d + "den.npy").data, back = npy::read(d + "back.npy").data;
    ASSERT_EQ(den.size(), back.size());
    double worst = 0;
    for (size_t i = 0; i < den.size(); ++i) worst = std::max(worst, double(std::abs(den[i] - back[i])));
    EXPECT_LT(worst, 1e-5) << "the archive holds the same motion";
  }
  const npz::Members f = npz::read(d + "den.npz");
  for (const char* k : {"root_orient", "pose_body", "trans", "mocap_frame_rate", "mocap_framerate", "gender", "poses"})
    EXPECT_EQ(f.count(k), 1u) << k;
  // inbetween, convert and generate write it too; generate one archive per motion.
  EXPECT_EQ(run("inbetween --backend cpu --in " + d + "walk.bvh --gap 10:20 --out " + d + "ib.bvh --npz " + d + "ib.npz").code, 0);
  EXPECT_EQ(run("convert --in " + d + "walk.bvh --out " + d + "c.bvh --npz " + d + "c.npz").code, 0);
  EXPECT_EQ(run("generate --backend cpu --frames 20 --count 2 --out " + d + "g.npy --npz " + d + "g.npz").code, 0);
  for (const char* out : {"ib.npz", "c.npz", "g0.npz", "g1.npz"}) EXPECT_TRUE(fs::exists(dir / out)) << out;
  EXPECT_EQ(run("convert --in " + d + "walk.bvh --out " + d + "x.bvh --npz " + d + "x.npy").code, 2) << "--npz names an .npz";
  fs::remove_all(dir);
}

TEST(Cli, ViewWritesAPageForAnyMotions) {
  const fs::path dir = test::scratch("cli_view");
  const std::string d = dir.string() + "/";
  bvh::write(to_bvh(synthetic_walk(40)), d + "walk.bvh");
  npy::write(positions_array(synthetic_walk(30)), d + "short.npy");
  const Result r = run("view " + d + "walk.bvh " + d + "short.npy --out " + d + "v.html");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string html = io::read_file(d + "v.html");
  EXPECT_NE(html.find("walk cut to 30 frames"), std::string::npos) << "the longer one is cut to the shorter";
  EXPECT_NE(html.find("\"side\":true"), std::string::npos) << "several motions open side by side";
  EXPECT_EQ(run("view " + d + "walk.bvh " + d + "short.npy --overlay --out " + d + "o.html").code, 0);
  EXPECT_NE(io::read_file(d + "o.html").find("\"side\":false"), std::string::npos);
  EXPECT_EQ(run("view " + d + "walk.bvh --out " + d + "v.npy").code, 2) << "--out names a page";
  expect_input_error("view " + d + "missing.bvh --out " + d + "m.html", dir / "m.html");
  // generate --report: every motion side by side.
  ASSERT_EQ(run("generate --backend cpu --count 2 --frames 20 --out " + d + "g.npy --report " + d + "gen").code, 0);
  EXPECT_NE(io::read_file(d + "gen/view.html").find("motion 1"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Cli, DocsListEveryFlag) {
  // docs/cli.md has a section per command that names every flag its --help prints.
  const std::string doc = io::read_file(NRMF_SOURCE_DIR "/docs/cli.md");
  for (const char* c : {"info", "convert", "dataset", "demo", "check", "train", "score", "project", "denoise", "inbetween", "generate",
                        "fit2d", "view", "benchmark denoise", "benchmark fit2d", "benchmark inbetween"}) {
    const size_t at = doc.find(std::string("## `nrmf ") + c + "`");
    ASSERT_NE(at, std::string::npos) << c << " has no section";
    const std::string section = doc.substr(at, doc.find("\n## ", at + 1) - at);
    const std::string help = run(std::string(c) + " --help").out;
    for (size_t p = 0; (p = help.find("--", p)) != std::string::npos;) {
      size_t e = p + 2;
      while (e < help.size() && (std::isalnum(static_cast<unsigned char>(help[e])) || help[e] == '-')) ++e;
      const std::string flag = help.substr(p, e - p);
      if (flag.size() > 2) {
        EXPECT_NE(section.find(flag), std::string::npos) << c << ": " << flag << " is not in docs/cli.md";
      }
      p = e;
    }
  }
}

TEST(Cli, BatchRunsSkipFinishedOutputsAndReportBadFiles) {
  const fs::path dir = test::scratch("cli_batch");
  fs::create_directories(dir / "in");
  for (int i = 0; i < 2; ++i) bvh::write(to_bvh(synthetic_walk(20 + 5 * i)), (dir / "in" / ("walk" + std::to_string(i) + ".bvh")).string());
  write_text(dir / "in" / "broken.bvh", "HIERARCHY\nROOT x\n{\n");
  const std::string out = (dir / "out").string();
  Result r = run("convert --in " + (dir / "in").string() + " --out " + out + " --joints " + (dir / "joints").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("failed: " + (dir / "in" / "broken.bvh").string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nrmf: error: 1 of 3 inputs failed"), std::string::npos) << r.err;
  for (const char* f : {"out/walk0.bvh", "out/walk1.bvh", "joints/walk0.npy", "joints/walk1.npy"}) EXPECT_TRUE(fs::exists(dir / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "out" / "broken.bvh"));
  auto m = nlohmann::json::parse(io::read_file(out + "/metrics.json"));
  EXPECT_EQ(m["written"], 2);
  EXPECT_EQ(m["failed"], 1);
  EXPECT_EQ(bvh::read(out + "/walk1.bvh").frames, 25);
  // Finished outputs are skipped; --force redoes them; a glob picks the good files only.
  r = run("convert --in " + (dir / "in").string() + " --out " + out);
  m = nlohmann::json::parse(io::read_file(out + "/metrics.json"));
  EXPECT_EQ(m["skipped"], 2);
  EXPECT_EQ(m["written"], 0);
  r = run("convert --force --in '" + (dir / "in" / "walk*.bvh").string() + "' --out " + out);
  EXPECT_EQ(r.code, 0) << r.err;
  m = nlohmann::json::parse(io::read_file(out + "/metrics.json"));
  EXPECT_EQ(m["written"], 2);
  EXPECT_EQ(m["inputs"][0]["metrics"]["command"], "convert");
  // The outputs feed the next batch command.
  r = run("score --in " + out + " --out " + (dir / "scores").string());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "scores" / "walk0.csv"));
  fs::remove_all(dir);
}

// `nrmf project` with its defaults lowers the mean pose field of an implausible motion
// and never hands back a frame less plausible than it was given, even with the library's
// overshooting full step (--alpha 1); --rule joints lowers it too while keeping the joints.
TEST(Cli, ProjectLowersThePoseFieldAndNeverRaisesAFrame) {
  const auto dir = nrmf::test::scratch("project");
  nrmf::Motion m = nrmf::synthetic_walk(60);
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 1);
  for (int t = 0; t < m.frames; ++t)
    for (int j = 1; j < m.joints(); ++j)
      m.rotation(t, j) = nrmf::so3::canonical_hemisphere(
          nrmf::so3::plus(m.rotation(t, j), Eigen::Vector3d(Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * 0.3)));
  nrmf::bvh::write(nrmf::to_bvh(m), (dir / "in.bvh").string());
  const std::vector<Eigen::Vector3d> given = m.joint_positions();
  std::map<std::string, double> moved;  // mean joint move (mm) per run
  for (const std::string extra : {"", " --alpha 1", " --rule joints"}) {
    const Result r = run("project --backend cpu --in " + (dir / "in.bvh").string() + " --out " + (dir / "out.bvh").string() +
                         " --metrics-out " + (dir / "m.json").string() + extra);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(nrmf::io::read_file((dir / "m.json").string()));
    EXPECT_LE(j["pose_f_mean_after"].get<double>(), j["pose_f_mean_before"].get<double>()) << extra;
    if (extra != " --alpha 1") {
      EXPECT_LT(j["pose_f_mean_after"].get<double>(), 0.8 * j["pose_f_mean_before"].get<double>()) << extra;
    }
    if (extra.empty()) {
      EXPECT_DOUBLE_EQ(j["alpha"].get<double>(), 0.05);  // the default, gentler than the library's 1
    }
    const std::vector<Eigen::Vector3d> out = nrmf::import_file((dir / "out.bvh").string()).motion.joint_positions();
    ASSERT_EQ(out.size(), given.size());
    double sum = 0;
    for (size_t i = 0; i < out.size(); ++i) sum += (out[i] - given[i]).norm();
    moved[extra] = 1000 * sum / double(out.size());
  }
  // --rule joints keeps the joints where RMF-Grad's step moves them.
  EXPECT_LT(moved[" --rule joints"], 0.3 * moved[""]) << moved[" --rule joints"] << " mm against " << moved[""];
  std::filesystem::remove_all(dir);
}

// `mpirun -n 2 nrmf denoise --in DIR` deals the clips out over two ranks; the outputs are
// byte for byte what one process writes, metrics.json names both ranks and each input's time, and
// a bad clip fails alone (exit 1, reported once by rank 0). Fails in CI without MPI, skips
// visibly elsewhere.
TEST(Mpi, BatchDenoiseOnTwoRanksEqualsOneProcess) {
  NRMF_REQUIRE_MPIRUN();
  const fs::path dir = test::scratch("mpi_batch");
  fs::create_directories(dir / "in");
  const int lengths[] = {30, 45, 24, 36, 28, 40};
  for (int k = 0; k < 6; ++k)
    npy::write(noisy_joints(positions_array(synthetic_walk(lengths[k])), 10 + unsigned(k)),
               (dir / "in" / ("clip" + std::to_string(k) + ".npy")).string());
  const std::string mpirun = test::kMpirun2;
  const std::string args = "denoise --backend cpu --threads 1 --in " + (dir / "in").string() + " --out ";
  ASSERT_EQ(run(args + (dir / "one").string()).code, 0);
  const Result r = run(args + (dir / "two").string(), mpirun);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("6 inputs: 6 written, 0 skipped, 0 failed (2 ranks)"), std::string::npos) << r.err;
  for (int k = 0; k < 6; ++k) {
    const std::string name = "clip" + std::to_string(k) + ".npy";
    EXPECT_EQ(io::read_file((dir / "one" / name).string()), io::read_file((dir / "two" / name).string())) << name;
  }
  const auto m = nlohmann::json::parse(io::read_file((dir / "two" / "metrics.json").string()));
  EXPECT_EQ(m["ranks"], 2);
  std::set<int> ranks;
  for (const auto& item : m["inputs"]) {
    ranks.insert(item["rank"].get<int>());
    EXPECT_GT(item["seconds"].get<double>(), 0.0);
  }
  EXPECT_EQ(ranks, (std::set<int>{0, 1})) << m.dump(1);
  // A broken clip fails alone: the rest are written, both ranks exit 1, one report.
  write_text(dir / "in" / "broken.npy", "not an npy file");
  const Result bad = run(args + (dir / "three").string(), mpirun);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("1 of 7 inputs failed"), std::string::npos) << bad.err;
  auto lines_with = [&](const std::string& what) {
    size_t n = 0;
    for (size_t p = 0; (p = bad.err.find(what, p)) != std::string::npos; p += what.size()) ++n;
    return n;
  };
  EXPECT_EQ(lines_with("nrmf: error: "), 1u) << "one report, by rank 0: " << bad.err;
  EXPECT_EQ(lines_with("  failed: "), 1u) << bad.err;
  EXPECT_TRUE(fs::exists(dir / "three" / "clip5.npy"));
  fs::remove_all(dir);
}
