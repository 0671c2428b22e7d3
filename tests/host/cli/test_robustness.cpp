// docs/robustness.md as tests: the hostile-input table (every row runs the real `nrmf` command and
// expects exit 1, one clear line, no output, bounded time and memory), interrupted writes and
// training, and determinism across runs and thread counts.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <thread>

#include "cli_support.hpp"
#include "host/model/model.hpp"
#include "host/io/bvh.hpp"
#include "host/io/hdf5_file.hpp"
#include "host/io/npy.hpp"
#include "host/io/scene_sdf.hpp"
#include "host/io/npz.hpp"
#include "host/motion/motion.hpp"
#include "host/motion/motion_formats.hpp"
#include "host/motion/synthetic.hpp"
#include "kernels/error.hpp"
#include "test_support.hpp"

using namespace nrmf;
using namespace nrmf::test;

namespace {

// What every row's input is fed to. {IN} is the hostile file, {OUT} the output that must not appear,
// {BVH}, {NPY}, {KP}, {CAM} good companion inputs.
const char* kConvert = "convert --in {IN} --out {OUT}";
const char* kDenoise = "denoise --backend cpu --in {IN} --out {OUT}";
const char* kFit2dCamera = "fit2d --backend cpu --keypoints {KP} --camera {IN} --init {NPY} --out {OUT}";
const char* kFit2dKeypoints = "fit2d --backend cpu --keypoints {IN} --camera {CAM} --init {NPY} --out {OUT}";
const char* kDenoiseVisibility = "denoise --backend cpu --in {NPY} --visibility {IN} --out {OUT}";
const char* kConvertAmass = "convert --in {IN} --skeleton {BVH} --out {OUT}";
const char* kDenoiseScene = "denoise --backend cpu --in {NPY} --scene {IN} --out {OUT}";
const char* kScoreModel = "score --backend cpu --in {BVH} --model {IN} --out {OUT}";
// The model's motion library is read only where a command in-betweens.
const char* kInbetweenModel = "inbetween --backend cpu --in {BVH} --gap 10:20 --model {IN} --out {OUT}.bvh";

struct Row {
  const char* id;       // the row's name in docs/robustness.md
  const char* command;  // one of the templates above
  const char* expect;   // a fragment of the one error line
  std::function<void(const fs::path& in)> make;
};

std::string good_bvh(int frames = 12) { return bvh::format(to_bvh(synthetic_walk(frames))); }

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const size_t p = s.find(from);
  if (p == std::string::npos) throw std::logic_error("fixture: '" + from + "' not found");
  return s.replace(p, from.size(), to);
}

// The BVH with its last motion value replaced by `v`.
std::string with_last_value(const std::string& v) {
  std::string g = good_bvh();
  const size_t b = g.rfind(' ') + 1;
  return g.replace(b, g.size() - 1 - b, v);
}

std::string npy_with_header(const std::string& dict, size_t data_bytes) {
  std::string h = dict;
  h += std::string((64 - (10 + h.size() + 1) % 64) % 64, ' ') + "\n";
  std::string out = "\x93NUMPY";
  out += char(1);
  out += char(0);
  out += char(h.size() & 0xff);
  out += char(h.size() >> 8);
  return out + h + std::string(data_bytes, '\0');
}

// npy::format refuses NaN (as every writer of nrmf does): hostile files are assembled by hand.
std::string raw_npy(const npy::Array& a) {
  std::string shape;
  for (long d : a.shape) shape += std::to_string(d) + ", ";
  std::string out = npy_with_header("{'descr': '<f4', 'fortran_order': False, 'shape': (" + shape + "), }", 0);
  for (double v : a.data) {
    const float f = float(v);
    out.append(reinterpret_cast<const char*>(&f), 4);
  }
  return out;
}

npy::Array joints(int frames) { return positions_array(synthetic_walk(frames)); }

// Joints reused as keypoints: u, v from x, y and confidence 1.
npy::Array keypoints(int frames) {
  npy::Array a = joints(frames);
  for (size_t i = 2; i < a.data.size(); i += 3) a.data[i] = 1;
  return a;
}

// The AMASS fixture's members (10 frames at 60 fps), to break one at a time.
npz::Members amass() { return npz::read(NRMF_SOURCE_DIR "/fuzz/seeds/amass/walk10.npz"); }

void write_model(const fs::path& p, const std::function<void(Model&)>& edit) {
  Model m = load_model(NRMF_SOURCE_DIR "/models/nrmf.h5");
  m.motion_library.reset();  // these rows break other parts; writing the library would only take time
  edit(m);
  save_model(m, p.string());
}

void amend_model(const fs::path& p, const std::function<void(h5::File&)>& edit) {
  write_model(p, [](Model&) {});
  h5::File h = h5::File::open_rw(p.string());
  edit(h);
}

const std::vector<Row>& rows() {
  static const std::vector<Row> r = {
      // BVH
      {"bvh-empty", kConvert, "unexpected end of file", [](auto& in) { write_text(in, ""); }},
      {"bvh-truncated", kConvert, "",
       [](auto& in) {
         const auto g = good_bvh();
         write_text(in, g.substr(0, g.size() * 2 / 3));
       }},
      {"bvh-short-frame", kConvert, "values, expected",
       [](auto& in) {
         auto g = good_bvh();
         g.erase(g.rfind(' '));
         write_text(in, g + "\n");
       }},
      {"bvh-wrong-channel-count", kConvert, "CHANNELS count",
       [](auto& in) { write_text(in, replace(good_bvh(), "CHANNELS 3", "CHANNELS 9")); }},
      {"bvh-unknown-channel", kConvert, "unknown channel", [](auto& in) { write_text(in, replace(good_bvh(), "Zrotation", "Wrotation")); }},
      {"bvh-billion-frames", kConvert, "header announces",
       [](auto& in) { write_text(in, replace(good_bvh(), "Frames: 12", "Frames: 1000000000")); }},
      {"bvh-deep-hierarchy", kConvert, "deeper than",
       [](auto& in) {
         std::string s = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\n";
         for (int i = 0; i < 100000; ++i) s += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
         write_text(in, s);
       }},
      {"bvh-two-roots", kConvert, "more than one ROOT",
       [](auto& in) {
         const auto g = good_bvh();
         write_text(in, g.substr(0, g.find("MOTION")) + g.substr(g.find("ROOT")));
       }},
      {"bvh-nan", kConvert, "not finite", [](auto& in) { write_text(in, with_last_value("nan")); }},
      {"bvh-inf", kConvert, "not finite", [](auto& in) { write_text(in, with_last_value("-inf")); }},
      {"bvh-zero-frame-time", kConvert, "must be positive",
       [](auto& in) { write_text(in, replace(good_bvh(), "Frame Time: 0.0333333333333", "Frame Time: 0")); }},
      {"bvh-negative-frame-time", kConvert, "must be positive",
       [](auto& in) { write_text(in, replace(good_bvh(), "Frame Time: 0.0333333333333", "Frame Time: -0.0333")); }},
      {"bvh-absurd-frame-time", kConvert, "outside 0.0001..1 s",
       [](auto& in) { write_text(in, replace(good_bvh(), "Frame Time: 0.0333333333333", "Frame Time: 100000")); }},
      {"bvh-binary-garbage", kConvert, "expected 'HIERARCHY'",
       [](auto& in) {
         std::mt19937 rng(7);
         std::string s(4096, '\0');
         for (char& c : s) c = char(rng());
         write_text(in, s);
       }},
      {"bvh-unknown-skeleton", kConvert, "unsupported skeleton",
       [](auto& in) {
         write_text(in,
                    "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Yrotation Xrotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\n"
                    "MOTION\nFrames: 1\nFrame Time: 0.0333333\n0 0 0\n");
       }},
      {"bvh-directory", kConvert, "no .bvh, .npz files match", [](auto& in) { fs::create_directories(in); }},
      {"bvh-missing", kConvert, "cannot read", [](auto&) {}},
      {"bvh-unreadable-path", kConvert, "cannot read", [](auto& in) { write_text(in.parent_path() / "plain", "x"); }},
      // NPY joints (denoise)
      {"npy-empty", kDenoise, "magic", [](auto& in) { write_text(in, ""); }},
      {"npy-garbage-header", kDenoise, "'descr'",
       [](auto& in) { write_text(in, std::string("\x93NUMPY\x01\x00\x10\x00{'descr': bogus}", 26)); }},
      {"npy-truncated", kDenoise, "truncated",
       [](auto& in) {
         const auto s = npy::format(joints(10));
         write_text(in, s.substr(0, s.size() - 100));
       }},
      {"npy-wrong-shape", kDenoise, "expected shape (*,22,3)",
       [](auto& in) {
         npy::Array a = joints(10);
         a.shape = {10, 66};
         write_text(in, npy::format(a));
       }},
      {"npy-wrong-dtype", kDenoise, "dtype '<i4'",
       [](auto& in) { write_text(in, npy_with_header("{'descr': '<i4', 'fortran_order': False, 'shape': (10, 22, 3), }", 10 * 66 * 4)); }},
      {"npy-big-endian", kDenoise, "dtype '>f4'",
       [](auto& in) { write_text(in, npy_with_header("{'descr': '>f4', 'fortran_order': False, 'shape': (10, 22, 3), }", 10 * 66 * 4)); }},
      {"npy-fortran-order", kDenoise, "Fortran",
       [](auto& in) { write_text(in, npy_with_header("{'descr': '<f4', 'fortran_order': True, 'shape': (10, 22, 3), }", 10 * 66 * 4)); }},
      {"npy-billion-frames", kDenoise, "needs 264000000000",
       [](auto& in) {
         write_text(in, npy_with_header("{'descr': '<f4', 'fortran_order': False, 'shape': (1000000000, 22, 3), }", 66 * 4));
       }},
      {"npy-overflowing-shape", kDenoise, "too large",
       [](auto& in) {
         write_text(in, npy_with_header("{'descr': '<f4', 'fortran_order': False, 'shape': (4294967296, 4294967296, 22), }", 0));
       }},
      {"npy-nan", kDenoise, "[3,5,1] (frame 3, joint 5) is NaN",
       [](auto& in) {
         npy::Array a = joints(10);
         a.data[3 * 66 + 5 * 3 + 1] = std::nan("");
         write_text(in, raw_npy(a));
       }},
      {"npy-inf", kDenoise, "is infinite",
       [](auto& in) {
         npy::Array a = joints(10);
         a.data[7] = INFINITY;
         write_text(in, raw_npy(a));
       }},
      {"npy-directory", kDenoise, "no .npy, .bvh files match", [](auto& in) { fs::create_directories(in); }},
      {"npy-missing", kDenoise, "cannot read", [](auto&) {}},
      // Visibility masks (denoise --visibility) beside 10 frames of good joints
      {"visibility-wrong-shape", kDenoiseVisibility, "expected shape",
       [](auto& in) {
         write_text(in, npy::format(npy::Array{{10, 21}, std::vector<double>(210, 1.0)}));
       }},
      {"visibility-out-of-range", kDenoiseVisibility, "must lie in [0, 1]",
       [](auto& in) {
         npy::Array a{{10, 22}, std::vector<double>(220, 1.0)};
         a.data[47] = 2;
         write_text(in, npy::format(a));
       }},
      {"visibility-nan", kDenoiseVisibility, "is NaN",
       [](auto& in) {
         npy::Array a{{10, 22}, std::vector<double>(220, 1.0)};
         a.data[47] = std::nan("");
         write_text(in, raw_npy(a));
       }},
      // 2-D keypoints
      {"keypoints-nan-with-confidence", kFit2dKeypoints, "is NaN",
       [](auto& in) {
         npy::Array a = keypoints(10);
         a.data[4 * 66 + 2 * 3] = std::nan("");
         write_text(in, raw_npy(a));
       }},
      {"keypoints-negative-confidence", kFit2dKeypoints, "is negative",
       [](auto& in) {
         npy::Array a = keypoints(10);
         a.data[4 * 66 + 2 * 3 + 2] = -1;
         write_text(in, npy::format(a));
       }},
      // Camera JSON
      {"camera-invalid-json", kFit2dCamera, "not valid JSON (it ends too soon)", [](auto& in) { write_text(in, "{\"fx\": 1000,"); }},
      {"camera-bad-value", kFit2dCamera, "not valid JSON (stops at line 2, column 9)",
       [](auto& in) { write_text(in, "{\"fx\": 1000,\n  \"fy\": x}"); }},
      {"camera-not-an-object", kFit2dCamera, "expected a JSON object", [](auto& in) { write_text(in, "[1, 2, 3]"); }},
      {"camera-deep-nesting", kFit2dCamera, "not valid JSON", [](auto& in) { write_text(in, std::string(200000, '[')); }},
      {"camera-missing-key", kFit2dCamera, "missing number 'fy'",
       [](auto& in) {
         write_text(in, R"({"fx":1000,"cx":500,"cy":500,"width":1000,"height":1000,"R":[[1,0,0],[0,1,0],[0,0,1]],"t":[0,0,4]})");
       }},
      {"camera-not-a-rotation", kFit2dCamera, "not a rotation",
       [](auto& in) {
         write_text(in, R"({"fx":1000,"fy":1000,"cx":500,"cy":500,"width":1000,"height":1000,"R":[[2,0,0],[0,1,0],[0,0,1]],"t":[0,0,4]})");
       }},
      {"camera-absurd-size", kFit2dCamera, "'width' and 'height'",
       [](auto& in) {
         write_text(in, R"({"fx":1000,"fy":1000,"cx":500,"cy":500,"width":1e300,"height":1000,"R":[[1,0,0],[0,1,0],[0,0,1]],"t":[0,0,4]})");
       }},
      // Scene (PROX format): IN is SCENE.json, its grid IN's stem + _sdf.npy beside it
      {"scene-invalid-json", kDenoiseScene, "not valid JSON (it ends too soon)", [](auto& in) { write_text(in, "{\"min\": [0, 0,"); }},
      {"scene-missing-grid", kDenoiseScene, "scene-missing-grid_sdf.npy",
       [](auto& in) { write_text(in, R"({"min": [-2, -1, -2], "max": [2, 2, 2], "dim": 4})"); }},
      {"scene-wrong-grid-shape", kDenoiseScene, "expected shape (64,) or (4,4,4), found (4,4,5)",
       [](auto& in) {
         write_text(in, R"({"min": [-2, -1, -2], "max": [2, 2, 2], "dim": 4})");
         npy::write(npy::Array{{4, 4, 5}, std::vector<double>(80, 1.0)}, scene_sdf_path(in.string()));
       }},
      {"scene-nan", kDenoiseScene, "value at [0,1,3] is NaN",
       [](auto& in) {
         write_text(in, R"({"min": [-2, -1, -2], "max": [2, 2, 2], "dim": 4})");
         std::string b = npy::format(npy::Array{{4, 4, 4}, std::vector<double>(64, 1.0)});
         const float nan = NAN;
         std::memcpy(&b[b.size() - (64 - 7) * 4], &nan, 4);
         write_text(scene_sdf_path(in.string()), b);
       }},
      {"scene-empty-box", kDenoiseScene, "max must exceed min",
       [](auto& in) {
         write_text(in, R"({"min": [-2, -1, -2], "max": [2, -1, 2], "dim": 4})");
         npy::write(npy::Array{{64}, std::vector<double>(64, 1.0)}, scene_sdf_path(in.string()));
       }},
      {"scene-absurd-dim", kDenoiseScene, "'dim' must lie in [2, 2048]",
       [](auto& in) { write_text(in, R"({"min": [-2, -1, -2], "max": [2, 2, 2], "dim": 100000})"); }},
      // AMASS .npz
      {"amass-no-skeleton", kConvert, "name the body with --skeleton", [](auto& in) { write_text(in, npz::format(amass(), false)); }},
      {"amass-no-frame-rate", kConvertAmass, "nrmf does not guess",
       [](auto& in) {
         auto f = amass();
         f.erase("mocap_framerate");
         write_text(in, npz::format(f, true));
       }},
      {"amass-wrong-poses-shape", kConvertAmass, "at least 22 joints",
       [](auto& in) {
         auto f = amass();
         f["poses"] = npy::format(npy::Array{{10, 60}, std::vector<double>(600, 0.0)}, true);
         write_text(in, npz::format(f, false));
       }},
      {"amass-truncated", kConvertAmass, "end-of-central-directory",
       [](auto& in) {
         const auto b = npz::format(amass(), true);
         write_text(in, b.substr(0, b.size() / 2));
       }},
      {"amass-corrupted", kConvertAmass, "fails its CRC check",
       [](auto& in) {
         auto b = npz::format(amass(), false);
         b[b.find("mocap_framerate.npy") + 19 + 130] ^= 1;
         write_text(in, b);
       }},
      {"amass-zip-bomb", kConvertAmass, "implausible size",
       [](auto& in) {
         auto b = npz::format(amass(), true);
         const size_t cd = b.find("PK\x01\x02");
         b[cd + 27] = 0x7f;  // the first member now claims to inflate to 2 GiB
         write_text(in, b);
       }},
      // Model file
      {"model-empty", kScoreModel, "not a readable HDF5 file", [](auto& in) { write_text(in, ""); }},
      {"model-not-hdf5", kScoreModel, "not a readable HDF5 file", [](auto& in) { write_text(in, good_bvh()); }},
      {"model-truncated", kScoreModel, "",
       [](auto& in) {
         const auto s = io::read_file(NRMF_SOURCE_DIR "/models/nrmf.h5");
         write_text(in, s.substr(0, s.size() / 2));
       }},
      {"model-flipped-weight", kScoreModel, "do not match their checksum",
       [](auto& in) {
         write_model(in, [](Model&) {});
         const Model m = load_model(in.string());
         std::string bytes = io::read_file(in.string());
         const std::string w(reinterpret_cast<const char*>(&m.fields[1].params[100]), 16);
         const size_t at = bytes.find(w);
         if (at == std::string::npos || bytes.find(w, at + 1) != std::string::npos) throw std::logic_error("fixture: weight not unique");
         bytes[at] ^= 1;  // the lowest mantissa bit of one weight
         write_text(in, bytes);
       }},
      {"model-old-format", kScoreModel, "format version 1",
       [](auto& in) { amend_model(in, [](h5::File& h) { h.set_attr("/", "format_version", 1.0); }); }},
      {"model-absurd-architecture", kScoreModel, "more than the file holds",
       [](auto& in) { amend_model(in, [](h5::File& h) { h.set_attr("/fields/pose", "dec_hidden", "65536,65536,65536,65536"); }); }},
      {"model-cyclic-skeleton", kScoreModel, "does not precede",
       [](auto& in) {
         write_model(in, [](Model& m) {
           m.skeleton.parents[4] = 7;
           m.skeleton.parents[7] = 4;
         });
       }},
      {"model-cyclic-field-parents", kScoreModel, "must precede their children",
       [](auto& in) { write_model(in, [](Model& m) { m.fields[0].spec.parents[2] = 5; }); }},
      {"model-nan-weight", kScoreModel, "not finite", [](auto& in) { write_model(in, [](Model& m) { m.fields[2].params[7] = NAN; }); }},
      {"model-directory", kScoreModel, "not a readable HDF5 file", [](auto& in) { fs::create_directories(in); }},
      {"model-bad-library", kInbetweenModel, "unit must be a positive number",
       [](auto& in) {
         fs::copy_file(NRMF_SOURCE_DIR "/models/nrmf.h5", in);
         h5::File::open_rw(in.string()).set_attr("/motion_library", "unit", -1.0);
       }},
      {"model-missing", kScoreModel, "no model at", [](auto&) {}},
  };
  return r;
}

std::string fill(std::string cmd, const std::map<std::string, std::string>& v) {
  for (const auto& [k, s] : v)
    for (size_t p; (p = cmd.find(k)) != std::string::npos;) cmd.replace(p, k.size(), s);
  return cmd;
}

void PrintTo(const Row& r, std::ostream* os) { *os << r.id; }

class Hostile : public ::testing::TestWithParam<Row> {};

TEST_P(Hostile, ExitsOneWithOneLineAndNoOutput) {
  const Row& row = GetParam();
  const fs::path dir = scratch(std::string("hostile_") + row.id);
  // The unreadable path goes through a regular file, which denies access even to root.
  const std::string ext = std::string(row.id).rfind("amass-", 0) == 0 ? ".npz" : ".in";
  const fs::path in = std::string(row.id) == "bvh-unreadable-path" ? dir / "plain" / "x.bvh" : dir / (std::string(row.id) + ext);
  row.make(in);
  write_text(dir / "good.bvh", good_bvh(30));
  npy::write(joints(10), (dir / "init.npy").string());
  write_text(dir / "cam.json",
             R"({"fx":1000,"fy":1000,"cx":500,"cy":500,"width":1000,"height":1000,"R":[[1,0,0],[0,1,0],[0,0,1]],"t":[0,-1,4]})");
  npy::write(keypoints(10), (dir / "kp.npy").string());
  const fs::path out = dir / "out.result";
  const std::string args = fill(row.command, {{"{IN}", in.string()},
                                              {"{OUT}", out.string()},
                                              {"{BVH}", (dir / "good.bvh").string()},
                                              {"{NPY}", (dir / "init.npy").string()},
                                              {"{KP}", (dir / "kp.npy").string()},
                                              {"{CAM}", (dir / "cam.json").string()}});
  // Bounded time always; bounded memory where the address space is not the sanitizer's.
#ifdef NRMF_SANITIZED
  const std::string limits = "timeout 60 ";
#else
  const std::string limits = "ulimit -v 3000000 && timeout 60 ";
#endif
  const Result r = run(args, limits);
  EXPECT_EQ(r.code, 1) << args << "\n" << r.err;
  EXPECT_EQ(r.err.rfind("nrmf: error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line expected: " << r.err;
  EXPECT_NE(r.err.find(row.expect), std::string::npos) << "expected '" << row.expect << "' in: " << r.err;
  EXPECT_FALSE(fs::exists(out)) << "output written despite the error";
  EXPECT_FALSE(fs::exists(out.string() + ".bvh")) << "output written despite the error";
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Table, Hostile, ::testing::ValuesIn(rows()), [](const auto& info) {
  std::string n = info.param.id;
  std::replace(n.begin(), n.end(), '-', '_');
  return n;
});

// Inputs the fuzzers found (fuzz/regressions/<reader>/) are refused with an nrmf::Error, no crash.
TEST(Robustness, FuzzFindingsAreRefusedCleanly) {
  int seen = 0;
  for (const auto& e : fs::directory_iterator(NRMF_SOURCE_DIR "/fuzz/regressions/model")) {
    EXPECT_THROW(load_model(e.path().string()), Error) << e.path();
    ++seen;
  }
  EXPECT_GE(seen, 1);
}

// The documentation lists exactly the rows that are tested.
TEST(Robustness, DocumentedTableMatchesTheTests) {
  const std::string all = io::read_file(NRMF_SOURCE_DIR "/docs/robustness.md");
  const size_t from = all.find("## Hostile-input table");
  ASSERT_NE(from, std::string::npos);
  const std::string doc = all.substr(from, all.find("\n## ", from + 1) - from);
  std::set<std::string> documented;
  for (size_t p = 0; (p = doc.find("\n| `", p)) != std::string::npos;) {
    const size_t e = doc.find('`', p + 4);
    documented.insert(doc.substr(p + 4, e - p - 4));
    p = e;
  }
  std::set<std::string> tested;
  for (const Row& r : rows()) tested.insert(r.id);
  for (const auto& id : tested) EXPECT_TRUE(documented.count(id)) << id << " is tested but not in docs/robustness.md";
  for (const auto& id : documented) EXPECT_TRUE(tested.count(id)) << id << " is documented but not tested";
}

}  // namespace

// ---- Nothing lost: interrupted writes and training (docs/robustness.md) ----

extern char** environ;

namespace {

pid_t spawn(const std::string& args, const std::string& env = "") {
  const std::string cmd = env + " exec " + std::string(NRMF_BINARY) + " " + args + " >/dev/null 2>&1";
  const char* argv[] = {"sh", "-c", cmd.c_str(), nullptr};
  pid_t pid = -1;
  if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) return -1;
  return pid;
}

int wait_for(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

// Polls until `pred` holds or the process ends; true when `pred` held while it ran.
bool wait_until(pid_t pid, const std::function<bool()>& pred, double timeout_s = 60) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    if (pred()) return true;
    int status;
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return false;
}

bool has_temp(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().string().find(".tmp.") != std::string::npos) return true;
  return false;
}

void remove_temps(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().string().find(".tmp.") != std::string::npos) fs::remove(e.path());
}

}  // namespace

TEST(Interrupt, KilledWritesLeaveTheOldOrTheCompleteFile) {
  const fs::path dir = scratch("interrupt_write");
  const std::string out = (dir / "gen.npy").string();
  const std::string args = "generate --backend cpu --threads 1 --frames 60 --count 8 --out " + out;
  const std::string slow = "NRMF_TEST_WRITE_DELAY_US=3000";
  ASSERT_EQ(run(args + " --seed 4").code, 0);
  const std::string old_bytes = io::read_file(out);
  ASSERT_EQ(run(args + " --seed 3").code, 0);
  const std::string new_bytes = io::read_file(out);
  ASSERT_NE(old_bytes, new_bytes);

  int mid_write = 0;
  std::mt19937 rng(11);
  for (int trial = 0; trial < 9; ++trial) {
    write_text(out, old_bytes);
    const int sig = std::array<int, 3>{SIGKILL, SIGTERM, SIGINT}[trial % 3];
    const pid_t pid = spawn(args + " --seed 3", slow);
    ASSERT_GT(pid, 0);
    if (trial < 3) {
      // Kill while the temporary file is being written: the case the rename exists for.
      if (wait_until(pid, [&] { return has_temp(dir); })) ++mid_write;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(0, 600)(rng)));
    }
    kill(pid, sig);
    wait_for(pid);
    const std::string now = io::read_file(out);
    EXPECT_TRUE(now == old_bytes || now == new_bytes) << "trial " << trial << ": a partial file of " << now.size() << " bytes";
    // SIGINT and SIGTERM clean up after themselves; SIGKILL cannot, and leaves only a .tmp file.
    if (sig != SIGKILL) {
      EXPECT_FALSE(has_temp(dir)) << "trial " << trial << " left a temporary file";
    }
    remove_temps(dir);
  }
  EXPECT_EQ(mid_write, 3) << "the kills meant to land mid-write did not";
  fs::remove_all(dir);
}

TEST(Interrupt, KilledTrainingResumesToTheSameModel) {
  const fs::path dir = scratch("interrupt_train");
  fs::create_directories(dir / "data");
  for (int i = 0; i < 2; ++i)
    bvh::write(to_bvh(synthetic_walk(40 + 10 * i)), (dir / "data" / ("walk" + std::to_string(i) + ".bvh")).string());
  const std::string common =
      "train --threads 2 --data " + (dir / "data").string() + " --samples 400 --steps 120 --batch 64 --checkpoint-every 10";
  ASSERT_EQ(run(common + " --out " + (dir / "ref.h5").string()).code, 0);

  const std::string out = (dir / "m.h5").string();
  const pid_t pid = spawn(common + " --out " + out);
  ASSERT_GT(pid, 0);
  // Kill it once the velocity field has checkpointed: the pose field is done, velocity half-way.
  ASSERT_TRUE(wait_until(pid, [&] { return fs::exists(out + ".velocity.ckpt.h5"); })) << "training ended before it could be killed";
  kill(pid, SIGKILL);
  wait_for(pid);
  EXPECT_FALSE(fs::exists(out));
  const Result r = run(common + " --resume --out " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const Model a = load_model((dir / "ref.h5").string()), b = load_model(out);
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(a.fields[k].params.size(), b.fields[k].params.size());
    EXPECT_EQ(std::memcmp(a.fields[k].params.data(), b.fields[k].params.data(), a.fields[k].params.size() * sizeof(float)), 0)
        << "field " << k << " differs from the uninterrupted run";
  }
  fs::remove_all(dir);
}

// `mpirun -n 2 nrmf train` gives one process's model bit for bit after 200 steps a field
// (fixed-tree gradient sum) and the targets cache one process writes, with a sharded or a replicated index.
// A rank killed mid-training stops the job with one line from the survivor and no model; --resume
// under mpirun then ends at that same model. Fails in CI without MPI.
TEST(Mpi, TrainingOnTwoRanksEqualsOneProcess) {
  NRMF_REQUIRE_MPIRUN();
  const fs::path dir = scratch("mpi_train");
  fs::create_directories(dir / "data");
  for (int i = 0; i < 3; ++i)
    bvh::write(to_bvh(synthetic_walk(60 + 20 * i)), (dir / "data" / ("walk" + std::to_string(i) + ".bvh")).string());
  const std::string common = "train --data " + (dir / "data").string() + " --samples 1500 --steps 200 --batch 512 --checkpoint-every 50";
  ASSERT_EQ(run(common + " --threads 2 --out " + (dir / "one.h5").string()).code, 0);
  auto expect_same_model = [&](const std::string& name) {
    const Model a = load_model((dir / "one.h5").string()), b = load_model((dir / name).string());
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(a.fields[k].params.size(), b.fields[k].params.size());
      EXPECT_EQ(std::memcmp(a.fields[k].params.data(), b.fields[k].params.data(), a.fields[k].params.size() * sizeof(float)), 0)
          << name << ": field " << k << " differs from one process's";
    }
  };

  // Two ranks with a sharded index; rank 1 is killed once the velocity field has checkpointed (the
  // pose field done on two ranks), and --resume (a replicated index) finishes on two ranks.
  const std::string out = (dir / "three.h5").string(), err = (dir / "three.err").string();
  const std::string cmd =
      std::string("exec env ") + kMpirun2 + NRMF_BINARY + " " + common + " --threads 1 --shard-index --out " + out + " >/dev/null 2>" + err;
  const char* argv[] = {"sh", "-c", cmd.c_str(), nullptr};
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ), 0);
  ASSERT_TRUE(wait_until(pid, [&] { return fs::exists(out + ".velocity.ckpt.h5"); })) << "training ended before it could be killed";
  int killed = 0;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline, environ_text;
    try {
      cmdline = io::read_file((e.path() / "cmdline").string());
      environ_text = io::read_file((e.path() / "environ").string());
    } catch (const Error&) {
      continue;
    }
    if (cmdline.find(out) != std::string::npos && cmdline.rfind("mpirun", 0) == std::string::npos &&
        environ_text.find(std::string("OMPI_COMM_WORLD_RANK=1") + '\0') != std::string::npos)
      killed += kill(pid_t(std::stol(name)), SIGKILL) == 0;
  }
  EXPECT_EQ(killed, 1);
  const int status = wait_for(pid);
  EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const std::string text = io::read_file(err);
  size_t lines = 0;
  for (size_t p = 0; (p = text.find("nrmf: error: rank 0 of 2 stopped", p)) != std::string::npos; ++p) ++lines;
  EXPECT_EQ(lines, 1u) << text;
  EXPECT_EQ(text.find("nrmf: error: rank 1"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(has_temp(dir)) << "a temporary file was left";
  const Result resumed = run(common + " --threads 1 --resume --out " + out + " --metrics-out " + (dir / "three.json").string(), kMpirun2);
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(nlohmann::json::parse(io::read_file((dir / "three.json").string()))["ranks"], 2);
  expect_same_model("three.h5");
  // The targets cache is the file one process writes: pose and velocity from the killed run's
  // sharded index, acceleration from the resumed run's replicated one.
  const h5::File c1 = h5::File::open((dir / "one.h5.targets.h5").string()), c2 = h5::File::open(out + ".targets.h5");
  for (const char* g : {"/pose", "/velocity", "/acceleration"}) {
    std::vector<long> shape;
    EXPECT_EQ(c1.read_floats(std::string(g) + "/target", &shape), c2.read_floats(std::string(g) + "/target", &shape)) << g;
    EXPECT_EQ(c1.read_floats(std::string(g) + "/x", &shape), c2.read_floats(std::string(g) + "/x", &shape)) << g;
  }
  fs::remove_all(dir);
}

// ---- Determinism (docs/robustness.md) ----

TEST(Determinism, SameThreadsAreBitIdenticalAndThreadCountsAgree) {
  const fs::path dir = scratch("determinism");
  npy::Array noisy = joints(45);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 0.04);
  for (double& v : noisy.data) v += n(rng);
  npy::write(noisy, (dir / "noisy.npy").string());
  auto denoise = [&](int threads, const std::string& name) {
    const Result r = run("denoise --backend cpu --threads " + std::to_string(threads) + " --in " + (dir / "noisy.npy").string() +
                         " --out " + (dir / name).string());
    EXPECT_EQ(r.code, 0) << r.err;
    return io::read_file((dir / name).string());
  };
  const std::string a = denoise(1, "a.npy"), b = denoise(1, "b.npy"), c = denoise(2, "c.npy"), d = denoise(2, "d.npy");
  EXPECT_EQ(a, b) << "one thread: two runs differ";
  EXPECT_EQ(c, d) << "two threads: two runs differ";
  const npy::Array x = npy::parse(a, "a"), y = npy::parse(c, "c");
  ASSERT_EQ(x.data.size(), y.data.size());
  double worst = 0;
  for (size_t i = 0; i < x.data.size(); ++i) worst = std::max(worst, std::abs(x.data[i] - y.data[i]));
  EXPECT_LE(worst, 1e-6) << "1 vs 2 threads";
  fs::remove_all(dir);
}
