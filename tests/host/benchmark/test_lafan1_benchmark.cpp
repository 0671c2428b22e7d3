// `nrmf benchmark inbetween` on a tiny LaFAN1 folder in the real layout (host/benchmark/): the
// baselines' L2Q, L2P and NPSS equal the official protocol computed here from the files with Eigen,
// the truth through the canonical body and back onto the rig scores zero, and bad folders exit 1.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <complex>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "host/benchmark/inbetween_benchmark.hpp"
#include "host/import/import.hpp"
#include "host/motion/synthetic.hpp"
#include "lafan1_fixture.hpp"

using namespace nrmf;
using namespace nrmf::test;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

fs::path folder_in(const std::string& name) {
  const std::string walk = data_file("cmu/07_05.bvh");
  const Motion a = walk.empty() ? synthetic_walk(200) : import_file(walk).motion;
  return write_lafan1_folder(scratch(name), a, synthetic_walk(200));
}

// The official reading, written from the protocol: ZYX degrees per joint, the root's position
// channels, quaternion signs continued over time.
struct Clip {
  std::vector<int> parents;
  std::vector<Vector3d> offsets, root;
  std::vector<Quaterniond> q;  // frames x joints
  int frames = 0;
};
Clip read_clip(const fs::path& p) {
  const bvh::File f = bvh::read(p.string());
  Clip c;
  std::map<int, int> index;
  for (size_t s = 0; s < f.joints.size(); ++s)
    if (!f.joints[s].end_site) {
      index[int(s)] = int(c.parents.size());
      c.parents.push_back(f.joints[s].parent < 0 ? -1 : index.at(f.joints[s].parent));
      c.offsets.push_back(f.joints[s].offset);
    }
  const size_t J = c.parents.size(), nc = 6 + 3 * (J - 1);
  c.frames = f.frames;
  auto deg = [](double d) { return d * M_PI / 180; };
  for (int t = 0; t < f.frames; ++t) {
    const double* v = &f.values[size_t(t) * nc];
    c.root.emplace_back(v[0], v[1], v[2]);
    for (size_t j = 0; j < J; ++j) {
      const double* e = j == 0 ? v + 3 : v + 6 + 3 * (j - 1);
      Quaterniond q = Eigen::AngleAxisd(deg(e[0]), Vector3d::UnitZ()) * Eigen::AngleAxisd(deg(e[1]), Vector3d::UnitY()) *
                      Eigen::AngleAxisd(deg(e[2]), Vector3d::UnitX());
      if (t > 0 && q.dot(c.q[size_t(t - 1) * J + j]) < 0) q.coeffs() = -q.coeffs();
      c.q.push_back(q);
    }
  }
  return c;
}

// A window centred on its root's mean XZ and turned about Y so the root's +Y at frame 9 faces +X.
Clip window_of(const Clip& c, int start, int length) {
  const size_t J = c.parents.size();
  Clip w = c;
  w.frames = length;
  w.root.assign(c.root.begin() + start, c.root.begin() + start + length);
  w.q.assign(c.q.begin() + long(start) * long(J), c.q.begin() + long(start + length) * long(J));
  Vector3d mean = Vector3d::Zero();
  for (const Vector3d& r : w.root) mean += r / double(length);
  mean.y() = 0;
  const Vector3d f = w.q[9 * J] * Vector3d::UnitY();
  const Quaterniond turn(Eigen::AngleAxisd(-std::atan2(-f.z(), f.x()), Vector3d::UnitY()));
  for (int t = 0; t < length; ++t) {
    w.root[size_t(t)] = turn * (w.root[size_t(t)] - mean);
    w.q[size_t(t) * J] = turn * w.q[size_t(t) * J];
  }
  return w;
}

void fk(const Clip& c, const std::vector<Vector3d>& offsets, int t, std::vector<Quaterniond>& G, std::vector<Vector3d>& P) {
  const size_t J = c.parents.size();
  G.resize(J), P.resize(J);
  for (size_t j = 0; j < J; ++j) {
    const Quaterniond& l = c.q[size_t(t) * J + j];
    if (j == 0) {
      G[0] = l, P[0] = c.root[size_t(t)];
      continue;
    }
    const int p = c.parents[j];
    G[j] = G[size_t(p)] * l, P[j] = P[size_t(p)] + G[size_t(p)] * offsets[j];
  }
}

Quaterniond official_slerp(Quaterniond a, Quaterniond b, double w) {
  a.normalize(), b.normalize();
  double d = a.dot(b);
  if (d < 0) d = -d, b.coeffs() = -b.coeffs();
  double x = 1 - w, y = w;
  if (1 - d >= 0.01) x = std::sin((1 - w) * std::acos(d)) / std::sin(std::acos(d)), y = std::sin(w * std::acos(d)) / std::sin(std::acos(d));
  Quaterniond r;
  r.coeffs() = x * a.coeffs() + y * b.coeffs();
  return r.normalized();
}

}  // namespace

TEST(Lafan1Benchmark, BaselinesEqualTheOfficialProtocolComputedHere) {
  const fs::path dir = folder_in("lafan1_cli"), out = dir.parent_path() / "out";
  const Result r = run("benchmark inbetween --lafan1 " + dir.string() + " --library-train --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json config = nlohmann::json::parse(io::read_file((out / "config.json").string()));
  EXPECT_EQ(config["windows"], 2);
  EXPECT_EQ(config["train_files"].size(), 4u);  // subject6 and notes.bvh are not in the protocol
  EXPECT_EQ(config["training_windows"], 8);     // 90 frames: starts 0 and 20 (40 + 50 is not < 90)

  // The training statistics: windows of 50 frames at offset 20 of subjects 1-4; offsets of the
  // first training file by name (run1_subject4).
  std::vector<Clip> train;
  for (const char* name : {"run1_subject4", "walk1_subject1", "walk2_subject2", "walk3_subject3"})
    train.push_back(read_clip(dir / (std::string(name) + ".bvh")));
  const std::vector<Vector3d> offsets = train[0].offsets;
  const size_t J = offsets.size();
  std::vector<double> sum(3 * J, 0), sum2(3 * J, 0);
  double n = 0;
  std::vector<Quaterniond> G, Gp;
  std::vector<Vector3d> P, Pp;
  for (const Clip& c : train)
    for (int s = 0; s + 50 < c.frames; s += 20) {
      const Clip w = window_of(c, s, 50);
      for (int t = 0; t < 50; ++t, ++n) {
        fk(w, c.offsets, t, G, P);
        for (size_t k = 0; k < 3 * J; ++k) sum[k] += P[k / 3][int(k % 3)], sum2[k] += P[k / 3][int(k % 3)] * P[k / 3][int(k % 3)];
      }
    }
  std::vector<double> mean(3 * J), sd(3 * J);
  for (size_t k = 0; k < 3 * J; ++k) mean[k] = sum[k] / n, sd[k] = std::sqrt(sum2[k] / n - mean[k] * mean[k]);

  // The test windows (one per subject5 file at start 0, files by name) and both baselines.
  std::vector<Clip> test;
  for (const char* name : {"dance2_subject5", "walk1_subject5"})
    test.push_back(window_of(read_clip(dir / (std::string(name) + ".bvh")), 0, 65));
  const auto rows = read_csv(out / "metrics.csv");
  for (int gap : {5, 15, 30, 45})
    for (const char* method : {"zero-velocity", "interpolation (SLERP / LERP)"}) {
      double l2q = 0, l2p = 0, frames = 0, emd_w = 0, weight = 0;
      for (const Clip& w : test) {
        Clip pred = w;
        for (int t = 10; t < 10 + gap; ++t) {
          const double a = double(t - 9) / (gap + 1);
          pred.root[size_t(t)] =
              std::string(method) == "zero-velocity" ? w.root[9] : Vector3d(w.root[9] + a * (w.root[size_t(10 + gap)] - w.root[9]));
          for (size_t j = 0; j < J; ++j)
            pred.q[size_t(t) * J + j] =
                std::string(method) == "zero-velocity" ? w.q[9 * J + j] : official_slerp(w.q[9 * J + j], w.q[size_t(10 + gap) * J + j], a);
        }
        std::vector<std::vector<double>> qt(4 * J), qp(4 * J);
        for (int t = 10; t < 10 + gap; ++t, ++frames) {
          fk(w, offsets, t, G, P);
          fk(pred, offsets, t, Gp, Pp);
          double q2 = 0, p2 = 0;
          for (size_t j = 0; j < J; ++j) {
            q2 += (Gp[j].coeffs() - G[j].coeffs()).squaredNorm();
            for (int d = 0; d < 3; ++d) p2 += std::pow((Pp[j][d] - P[j][d]) / sd[3 * j + size_t(d)], 2);
            const Eigen::Vector4d a(G[j].w(), G[j].x(), G[j].y(), G[j].z()), b(Gp[j].w(), Gp[j].x(), Gp[j].y(), Gp[j].z());
            for (int c = 0; c < 4; ++c) qt[4 * j + size_t(c)].push_back(a[c]), qp[4 * j + size_t(c)].push_back(b[c]);
          }
          l2q += std::sqrt(q2), l2p += std::sqrt(p2);
        }
        for (size_t f = 0; f < 4 * J; ++f) {
          std::vector<double> pt(static_cast<size_t>(gap)), pp(static_cast<size_t>(gap));
          double tt = 0, tp = 0;
          for (int k = 0; k < gap; ++k) {
            std::complex<double> xt = 0, xp = 0;
            for (int t = 0; t < gap; ++t) {
              const std::complex<double> e = std::polar(1.0, -2 * M_PI * k * t / gap);
              xt += qt[f][size_t(t)] * e, xp += qp[f][size_t(t)] * e;
            }
            pt[size_t(k)] = std::norm(xt.real()), pp[size_t(k)] = std::norm(xp.real()), tt += pt[size_t(k)], tp += pp[size_t(k)];
          }
          double ct = 0, cp = 0, emd = 0;
          for (int k = 0; k < gap; ++k) ct += pt[size_t(k)] / tt, cp += pp[size_t(k)] / tp, emd += std::abs(ct - cp);
          emd_w += emd * tt, weight += tt;
        }
      }
      const auto row = std::find_if(rows.begin(), rows.end(), [&](const auto& x) { return x[0] == std::to_string(gap) && x[1] == method; });
      ASSERT_NE(row, rows.end()) << gap << " " << method;
      EXPECT_NEAR(std::stod((*row)[3]), l2q / frames, 1e-6 * l2q / frames) << gap << " " << method;
      EXPECT_NEAR(std::stod((*row)[4]), l2p / frames, 1e-6 * l2p / frames) << gap << " " << method;
      EXPECT_NEAR(std::stod((*row)[5]), emd_w / weight, 1e-6 * emd_w / weight + 1e-9) << gap << " " << method;
    }
  // NRMF fills the gap far closer than holding the last frame, and its rows are on every gap.
  for (int gap : {15, 30, 45}) {
    auto l2p = [&](const std::string& method) {
      const auto row = std::find_if(rows.begin(), rows.end(), [&](const auto& x) { return x[0] == std::to_string(gap) && x[1] == method; });
      return row == rows.end() ? -1.0 : std::stod((*row)[4]);
    };
    const double nrmf = l2p("NRMF (nrmf inbetween's default priors)"), hold = l2p("zero-velocity");
    EXPECT_GT(nrmf, 0) << gap;
    EXPECT_LT(nrmf, 0.7 * hold) << gap;
    // The training actors' motion as the library: a row of its own, as plausible.
    const double own = l2p("NRMF with the training actors as the motion library (--library-train)");
    EXPECT_GT(own, 0) << gap;
    EXPECT_LT(own, 0.7 * hold) << gap;
  }
  const std::string summary = io::read_file((out / "summary.md").string());
  EXPECT_NE(summary.find("interpolation, reported"), std::string::npos);
  EXPECT_EQ(read_csv(out / "windows.csv").size(), 1 + 4 * 5 * 2u);
  EXPECT_EQ(config["library_train"], true);
}

TEST(Lafan1Benchmark, TheTruthThroughTheCanonicalBodyAndBackScoresZero) {
  const fs::path dir = folder_in("lafan1_round_trip");
  const std::vector<benchmark::Lafan1File> files = benchmark::find_lafan1_files(dir.string());
  ASSERT_EQ(files.size(), 7u);  // notes.bvh is not a LaFAN1 name
  const SourceProfile map = read_joint_map(std::string(NRMF_SOURCE_DIR) + "/maps/lafan1.json");
  benchmark::Lafan1StatsBuilder stats;
  for (const auto& f : files)
    if (f.subject != "subject5" && f.subject != "subject6") stats.add(benchmark::lafan1_anim(bvh::read(f.path)));
  const benchmark::Lafan1Stats s = stats.finish();
  for (const auto& f : files) {
    if (f.subject != "subject5") continue;
    const benchmark::Lafan1Clip clip = benchmark::read_lafan1_clip(f, map);
    const benchmark::Lafan1Window w = benchmark::lafan1_window(clip.anim, 0, 65, 10);
    for (int gap : {5, 30}) {
      const Motion truth = benchmark::canonical_window(clip, w, 10, gap);
      benchmark::TransitionScore back, slerp;
      const auto [l2q, l2p] =
          benchmark::score_transition(benchmark::on_lafan1_rig(clip, w, truth, 10, gap), w, clip.anim.parents, s, 10, gap, back);
      EXPECT_LT(l2q, 1e-6) << f.name << " gap " << gap;
      EXPECT_LT(l2p, 1e-6) << f.name << " gap " << gap;
      // The canonical SLERP is a motion of its own on the rig: not the truth.
      benchmark::score_transition(benchmark::on_lafan1_rig(clip, w, tto::slerp_inbetween(truth, 10, 10 + gap), 10, gap), w,
                                  clip.anim.parents, s, 10, gap, slerp);
      EXPECT_GT(slerp.l2p(), 1e-3) << f.name << " gap " << gap;
    }
  }
}

TEST(Lafan1Benchmark, BadFoldersExitOneWithOneLine) {
  const fs::path dir = folder_in("lafan1_bad"), out = dir.parent_path() / "bad_out";
  expect_input_error("benchmark inbetween --lafan1 " + (dir / "missing").string() + " --out " + out.string(), out);
  expect_input_error("benchmark inbetween --lafan1 " + dir.string() + " --gaps 5,x --out " + out.string(), out);
  expect_input_error("benchmark inbetween --lafan1 " + dir.string() + " --gaps 50 --out " + out.string(), out);
  const fs::path empty = dir.parent_path() / "empty";
  fs::create_directories(empty);
  write_text(empty / "notes.bvh", "HIERARCHY\n");
  expect_input_error("benchmark inbetween --lafan1 " + empty.string() + " --out " + out.string(), out);
  // No test actor.
  const fs::path no_test = dir.parent_path() / "no_test";
  fs::create_directories(no_test);
  fs::copy_file(dir / "walk1_subject1.bvh", no_test / "walk1_subject1.bvh");
  expect_input_error("benchmark inbetween --lafan1 " + no_test.string() + " --out " + out.string(), out);
  // A test file of another rig (a joint renamed) and a truncated one.
  const std::string text = io::read_file((dir / "walk1_subject5.bvh").string());
  std::string renamed = text;
  renamed.replace(renamed.find("LeftToe"), 7, "LeftToeBase");
  write_text(dir / "walk1_subject5.bvh", renamed);
  expect_input_error("benchmark inbetween --lafan1 " + dir.string() + " --out " + out.string(), out);
  write_text(dir / "walk1_subject5.bvh", text.substr(0, text.size() / 2));
  expect_input_error("benchmark inbetween --lafan1 " + dir.string() + " --out " + out.string(), out);
}
