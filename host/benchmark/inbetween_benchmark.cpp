// The LaFAN1 in-betweening benchmark's clips, rows and files (inbetween_benchmark.hpp).
#include "host/benchmark/inbetween_benchmark.hpp"

#include <chrono>
#include <cmath>

#include "host/import/rig_out.hpp"
#include "host/tto/prior.hpp"
#include "kernels/error.hpp"

namespace nrmf::benchmark {

using Eigen::Vector3d;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// evaluate_test.py's accepted ranges for the official baselines on the full test set, per gap
// 5 / 15 / 30 / 45: what a correct driver prints (lower bound, upper bound).
struct Expected {
  const char* method;
  double l2q[4][2], l2p[4][2], npss[4][2];
};
const Expected kExpected[] = {
    {"zero-velocity",
     {{0.550, 0.565}, {1.095, 1.105}, {1.505, 1.515}, {1.805, 1.815}},
     {{1.52295, 1.52305}, {3.69435, 3.69445}, {6.60015, 6.60025}, {9.32885, 9.32895}},
     {{0.00525, 0.00535}, {0.05215, 0.05225}, {0.23175, 0.23185}, {0.49175, 0.49185}}},
    {"interpolation",
     {{0.215, 0.225}, {0.615, 0.625}, {0.975, 0.985}, {1.245, 1.255}},
     {{0.37285, 0.37295}, {1.24875, 1.24885}, {2.31575, 2.31585}, {3.44685, 3.44695}},
     {{0.00225, 0.00235}, {0.03905, 0.03915}, {0.20125, 0.20135}, {0.44925, 0.44935}}},
};
int official_gap_index(int gap) {
  const int gaps[] = {5, 15, 30, 45};
  for (int k = 0; k < 4; ++k)
    if (gaps[k] == gap) return k;
  return -1;
}

}  // namespace

void check_protocol(const Lafan1Protocol& p) {
  if (p.gaps.empty()) throw Error("--gaps: no gap");
  for (int g : p.gaps)
    if (g < 1 || p.n_past + g + p.n_past > p.window)
      throw Error("--gaps: each gap must be 1 to " + std::to_string(p.window - 2 * p.n_past) + " frames, not " + std::to_string(g));
}

Lafan1Clip read_lafan1_clip(const Lafan1File& file, const SourceProfile& map) {
  Lafan1Clip c;
  c.file = file;
  c.bvh = bvh::read(file.path);
  c.anim = lafan1_anim(c.bvh);
  Imported im = import_bvh(c.bvh, file.path, false, &map);
  const double source_fps = 1.0 / snapped_frame_time(c.bvh.frame_time);
  if (std::abs(source_fps - 30.0) > 1e-6)
    throw Error(file.path + ": LaFAN1 is 30 fps; this file is " + std::to_string(source_fps) + " fps");
  c.first_frame = int(std::lround(im.start_time * 30.0));
  c.motion = std::move(im.motion);
  c.rig.profile = im.profile;
  c.rig.alignment = im.alignment;
  c.rig.start_time = 0;
  return c;
}

Motion canonical_window(const Lafan1Clip& clip, const Lafan1Window& w, int n_past, int gap) {
  const int from = w.start - clip.first_frame, count = n_past + gap + 1;
  if (from < 0 || from + count > clip.motion.frames)
    throw Error(clip.file.path + ": source frames " + std::to_string(w.start) + ".." + std::to_string(w.start + count - 1) +
                " are not all in its import (it dropped frames the protocol uses)");
  const int J = clip.motion.joints();
  Motion m;
  m.skeleton = clip.motion.skeleton;
  m.fps = clip.motion.fps;
  m.frames = count;
  m.root.assign(clip.motion.root.begin() + from, clip.motion.root.begin() + from + count);
  m.local.assign(clip.motion.local.begin() + long(from) * J, clip.motion.local.begin() + long(from + count) * J);
  return m;
}

Transition on_lafan1_rig(const Lafan1Clip& clip, const Lafan1Window& w, const Motion& result, int n_past, int gap) {
  const int count = n_past + gap + 1, nc = clip.bvh.channel_count();
  bvh::File window = clip.bvh;
  window.frames = count;
  window.values.assign(clip.bvh.values.begin() + long(w.start) * nc, clip.bvh.values.begin() + long(w.start + count) * nc);
  RigOutOptions ro;
  ro.changed_from = n_past - 1, ro.changed_to = n_past + gap;
  const RigOutput out = onto_source_rig(window, clip.rig, result, ro);
  const Lafan1Anim& a = clip.anim;
  const int J = a.joints(), S = int(window.joints.size());
  std::vector<Quatd> r(static_cast<size_t>(S));
  std::vector<Vector3d> t(static_cast<size_t>(S));
  Transition tr;
  std::vector<Quatd> previous(a.local.begin() + long(w.start + n_past - 1) * J, a.local.begin() + long(w.start + n_past) * J);
  for (int k = 0; k < gap; ++k) {
    bvh::evaluate(out.file, n_past + k, r.data(), t.data());
    tr.root.push_back(w.frame.root(t[size_t(a.file_joint[0])]));
    for (int j = 0; j < J; ++j) {
      Quatd q = r[size_t(a.file_joint[size_t(j)])];
      if (q.dot(previous[size_t(j)]) < 0) q = q.negated();
      previous[size_t(j)] = q;
      tr.local.push_back(j == 0 ? w.frame.root_rotation(q) : q);
    }
  }
  return tr;
}

std::vector<InbetweenWindowRef> lafan1_test_windows(const std::vector<Lafan1Clip>& clips, const Lafan1Protocol& p, int cap) {
  std::vector<std::vector<int>> starts(clips.size());
  std::vector<size_t> counts;
  for (size_t c = 0; c < clips.size(); ++c) counts.push_back((starts[c] = window_starts(clips[c].anim.frames, p.window, p.offset)).size());
  const std::vector<std::vector<bool>> take = deal_round_robin(counts, cap);
  std::vector<InbetweenWindowRef> out;
  for (size_t c = 0; c < clips.size(); ++c)
    for (size_t k = 0; k < starts[c].size(); ++k)
      if (take[c][k]) out.push_back({c, starts[c][k]});
  return out;
}

InbetweenBenchmark run_inbetween_benchmark(const Model& model, const FieldSet& fields, const std::vector<Lafan1Clip>& clips,
                                           const Lafan1Stats& stats, std::vector<InbetweenWindowRef> windows,
                                           const InbetweenBenchmarkOptions& o, const std::function<void(int, int)>& progress) {
  const Lafan1Protocol& p = o.protocol;
  InbetweenBenchmark b;
  b.windows = std::move(windows);
  if (b.windows.empty())
    throw Error("benchmark inbetween: no " + p.test_subject + " file holds a " + std::to_string(p.window) + "-frame window");
  check_protocol(p);
  const tto::Priors base = o.inbetween.priors.use;
  struct Run {
    std::string name;
    tto::Priors priors;
    const MotionLibrary* library = nullptr;  // null: the model's
  };
  std::vector<Run> runs = {{"NRMF (nrmf inbetween's default priors)", base},
                           {"no prior (--priors none: position smoothness only)", tto::Priors::none()}};
  if (o.library) runs.push_back({"NRMF with the training actors as the motion library (--library-train)", base, o.library});
  if (o.ablations)
    for (auto& [name, priors] : prior_ablations(base)) runs.push_back({std::move(name), priors});
  const size_t G = p.gaps.size();
  auto new_row = [&](const std::string& method, const std::string& priors) {
    InbetweenRow r{method, priors, std::vector<TransitionScore>(G), std::vector<double>(G, 0.0), {}};
    r.windows.resize(G);
    return r;
  };
  b.rows.push_back(new_row("zero-velocity", ""));
  b.rows.push_back(new_row("interpolation (SLERP / LERP)", ""));
  for (const Run& r : runs) b.rows.push_back(new_row(r.name, r.priors.to_string()));
  for (size_t w = 0; w < b.windows.size(); ++w) {
    const Lafan1Clip& clip = clips[b.windows[w].clip];
    const int J = clip.anim.joints();
    if (clip.anim.parents != stats.parents) throw Error(clip.file.path + ": its skeleton is not the training actors'");
    const Lafan1Window win = lafan1_window(clip.anim, b.windows[w].start, p.window, p.n_past);
    for (size_t g = 0; g < G; ++g) {
      const int gap = p.gaps[g];
      auto record = [&](InbetweenRow& row, const Transition& t, double seconds) {
        const auto [l2q, l2p] = score_transition(t, win, clip.anim.parents, stats, p.n_past, gap, row.gaps[g]);
        row.windows[g].push_back({l2q, l2p, seconds});
        row.seconds[g] += seconds / double(b.windows.size());
      };
      record(b.rows[0], zero_velocity(win, J, p.n_past, gap), 0);
      record(b.rows[1], interpolation(win, J, p.n_past, gap), 0);
      const Motion known = canonical_window(clip, win, p.n_past, gap);
      for (size_t r = 0; r < runs.size(); ++r) {
        tto::InbetweenOptions opt = o.inbetween;
        opt.priors.use = runs[r].priors;
        if (runs[r].library) opt.priors.library = runs[r].library;
        const auto t0 = std::chrono::steady_clock::now();
        const Motion filled = tto::nrmf_inbetween(model, fields, known, p.n_past, p.n_past + gap, opt).motion;
        const double sec = seconds_since(t0);
        record(b.rows[r + 2], on_lafan1_rig(clip, win, filled, p.n_past, gap), sec);
      }
    }
    if (progress) progress(int(w + 1), int(b.windows.size()));
  }
  return b;
}

BenchmarkFiles inbetween_benchmark_files(const InbetweenBenchmark& b, const std::vector<Lafan1Clip>& clips, const Lafan1Stats& stats,
                                         const InbetweenBenchmarkOptions& o, const std::string& command) {
  const Lafan1Protocol& p = o.protocol;
  BenchmarkFiles f;
  char line[512];
  std::snprintf(line, sizeof line,
                "%zu windows of %d frames (offset %d) from %zu %s files; %d context frames, the gap, the keyframe. Position statistics "
                "from %zu training windows (50 frames, offset 20) of ",
                b.windows.size(), p.window, p.offset, clips.size(), p.test_subject.c_str(), p.n_past, stats.windows);
  std::string train;
  for (const std::string& s : p.train_subjects) {
    if (!train.empty()) train += ", ";
    train += s;
  }
  f.summary_md = "# In-betweening on LaFAN1 (the official protocol)\n\nCommand: `" + command + "`.\n\n" + line + train +
                 ". L2Q: global quaternions, no sign alignment; L2P: global positions normalised by the training statistics; NPSS on "
                 "the global quaternions, pooled over windows as the official fast_npss. NRMF in-betweens each window on the canonical "
                 "body (the file imported through maps/lafan1.json) and is put back on LaFAN1's rig before scoring.\n";
  auto table = [&](const char* title, double (TransitionScore::*metric)() const, const double(Expected::*expected)[4][2], const char* fmt) {
    f.summary_md.append("\n## ").append(title).append("\n\n| method |");
    for (int g : p.gaps) f.summary_md.append(" ").append(std::to_string(g)).append(" |");
    f.summary_md += "\n|---|";
    for (size_t g = 0; g < p.gaps.size(); ++g) f.summary_md += "---|";
    f.summary_md += "\n";
    for (size_t r = 0; r < b.rows.size(); ++r) {
      f.summary_md.append("| ").append(b.rows[r].method).append(" |");
      for (size_t g = 0; g < p.gaps.size(); ++g) {
        std::snprintf(line, sizeof line, fmt, (b.rows[r].gaps[g].*metric)());
        f.summary_md.append(" ").append(line).append(" |");
      }
      f.summary_md += "\n";
      if (r > 1) continue;
      f.summary_md.append("| ").append(kExpected[r].method).append(", reported (the official evaluate_test.py's range) |");
      for (int g : p.gaps) {
        const int k = official_gap_index(g);
        if (k < 0) {
          f.summary_md += " - |";
          continue;
        }
        std::snprintf(line, sizeof line, " %.5f to %.5f |", (kExpected[r].*expected)[k][0], (kExpected[r].*expected)[k][1]);
        f.summary_md += line;
      }
      f.summary_md += "\n";
    }
  };
  table("L2Q", &TransitionScore::l2q, &Expected::l2q, "%.3f");
  table("L2P", &TransitionScore::l2p, &Expected::l2p, "%.4f");
  table("NPSS", &TransitionScore::npss, &Expected::npss, "%.4f");
  f.summary_md += "\nSeconds per window (NRMF):";
  for (size_t g = 0; g < p.gaps.size(); ++g) {
    std::snprintf(line, sizeof line, " gap %d %.3f;", p.gaps[g], b.rows[2].seconds[g]);
    f.summary_md += line;
  }
  f.summary_md += "\n\n";
  // On the full test set the baselines must land in the official ranges, or the driver is wrong.
  if (b.windows.size() == 2232) {
    int inside = 0, cells = 0;
    for (size_t r = 0; r < 2; ++r)
      for (size_t g = 0; g < p.gaps.size(); ++g) {
        const int k = official_gap_index(p.gaps[g]);
        if (k < 0) continue;
        const TransitionScore& s = b.rows[r].gaps[g];
        for (const auto& [v, range] :
             {std::pair{s.l2q(), kExpected[r].l2q[k]}, std::pair{s.l2p(), kExpected[r].l2p[k]}, std::pair{s.npss(), kExpected[r].npss[k]}})
          inside += v >= range[0] && v < range[1], ++cells;
      }
    std::snprintf(line, sizeof line, "The full test set (2232 windows): %d of %d baseline cells inside the official ranges%s.\n", inside,
                  cells, inside == cells ? "" : " (this driver does not reproduce the official code on this copy of LaFAN1)");
    f.summary_md += line;
  } else {
    std::snprintf(line, sizeof line,
                  "This run has %zu test windows, not the full test set's 2232: the official ranges hold for those 2232 only.\n",
                  b.windows.size());
    f.summary_md += line;
  }
  f.summary_md +=
      "The NRMF paper's own in-betweening rows are not printed: no source this repository holds states them. Differences from the "
      "paper's protocol: docs/benchmarks.md.\n";
  f.metrics_csv = "gap,method,priors,l2q,l2p,npss,seconds,windows\n";
  f.windows_csv = "file,start,gap,method,l2q,l2p,seconds\n";
  for (size_t g = 0; g < p.gaps.size(); ++g)
    for (const InbetweenRow& r : b.rows) {
      const TransitionScore& s = r.gaps[g];
      std::snprintf(line, sizeof line, "%d,\"%s\",\"%s\",%.10g,%.10g,%.10g,%.4f,%zu\n", p.gaps[g], r.method.c_str(), r.priors.c_str(),
                    s.l2q(), s.l2p(), s.npss(), r.seconds[g], s.windows);
      f.metrics_csv += line;
      for (size_t w = 0; w < r.windows[g].size(); ++w) {
        const InbetweenWindowScore& x = r.windows[g][w];
        std::snprintf(line, sizeof line, "%s,%d,%d,\"%s\",%.6f,%.6f,%.4f\n", clips[b.windows[w].clip].file.name.c_str(), b.windows[w].start,
                      p.gaps[g], r.method.c_str(), x.l2q, x.l2p, x.seconds);
        f.windows_csv += line;
      }
    }
  return f;
}

}  // namespace nrmf::benchmark
