// Experiment: import accuracy over all of the data (DESIGN §3). Canonical FK of every
// imported motion against the source's mapped joint positions at the same times, per joint and
// per source; also the consistency of the per-file rest-pose alignment within each source.
// Usage: build/import_accuracy [DATA_DIR] [RESULTS_DIR]   (defaults: $NRMF_DATA, results/import)
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "host/dataset/dataset.hpp"
#include "host/import/import.hpp"
#include "host/import/retarget.hpp"
#include "experiment_support.hpp"
#include "host/io/text_file.hpp"

using namespace nrmf;
namespace fs = std::filesystem;

namespace {

struct Acc {
  std::array<double, kCanonicalJoints> sum{}, max{};
  long samples = 0;
  int files = 0;
  long frames = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const std::string data = experiments::data_dir_arg(argc, argv, 1);
  const std::string out_dir = experiments::arg_or(argc, argv, 2, "results/import");
  try {
    const auto files = find_bvh_files({data});
    std::vector<Imported> im(files.size());
    std::vector<std::string> err(files.size());
#pragma omp parallel for schedule(dynamic)
    for (size_t i = 0; i < files.size(); ++i) {
      try {
        im[i] = import_file(files[i]);
      } catch (const std::exception& e) {
        err[i] = e.what();
      }
    }
    for (const auto& e : err)
      if (!e.empty()) throw std::runtime_error(e);

    std::map<std::string, Acc> per_source;
    std::string csv = "file,profile,frames,mean_mm,max_mm\n";
    for (size_t i = 0; i < files.size(); ++i) {
      const Imported& x = im[i];
      const auto P = x.motion.joint_positions();
      Acc& a = per_source[x.report.profile];
      ++a.files;
      a.frames += x.motion.frames;
      double fsum = 0, fmax = 0;
      long fn = 0;
      for (int t = 0; t < x.motion.frames; ++t) {
        if (!x.exact[t]) continue;  // compare only where the output time hits a source frame
        for (int j = 0; j < kCanonicalJoints; ++j) {
          const double e = (P[size_t(t) * kCanonicalJoints + j] - x.source_positions[size_t(t) * kCanonicalJoints + j]).norm() * 1000;
          a.sum[j] += e;
          a.max[j] = std::max(a.max[j], e);
          fsum += e;
          fmax = std::max(fmax, e);
          ++fn;
        }
        ++a.samples;
      }
      char line[512];
      std::snprintf(line, sizeof line, "%s,%s,%d,%.6f,%.6f\n", fs::relative(files[i], data).string().c_str(), x.report.profile.c_str(),
                    x.motion.frames, fn ? fsum / fn : 0.0, fmax);
      csv += line;
    }

    std::string md = "# Import accuracy\n\nCommand: `build/import_accuracy " + std::string(argc > 1 ? argv[1] : "") +
                     (argc > 2 ? std::string(" ") + argv[2] : "") +
                     "` (data: `$NRMF_DATA` or `../shared/data`).\n\n"
                     "Canonical forward kinematics of every imported motion (30 fps, metres) against the source's "
                     "joint positions mapped to SMPL-22 (data README table; Bandai spine2 = midpoint of Spine and "
                     "Chest), at output frames whose time coincides with a source frame. Floor (issue 2): mean over "
                     "joints <= 5 mm, no joint's mean above 12 mm.\n\n";
    md += "| joint |";
    for (auto& [k, a] : per_source) md += " " + k + " mean mm | " + k + " max mm |";
    md += "\n|---|";
    for (size_t k = 0; k < per_source.size(); ++k) md += "---|---|";
    md += "\n";
    nlohmann::json summary;
    bool pass = true;
    std::array<double, kCanonicalJoints> all_sum{};
    long all_samples = 0;
    for (int j = 0; j < kCanonicalJoints; ++j) {
      md += "| " + canonical_body().names[j] + " |";
      for (auto& [k, a] : per_source) {
        char c[64];
        std::snprintf(c, sizeof c, " %.5f | %.5f |", a.sum[j] / a.samples, a.max[j]);
        md += c;
      }
      md += "\n";
    }
    md += "\n| source | files | frames | mean over joints (mm) | worst joint mean (mm) | max (mm) |\n|---|---|---|---|---|---|\n";
    for (auto& [k, a] : per_source) {
      double mean = 0, worst = 0, mx = 0;
      for (int j = 0; j < kCanonicalJoints; ++j) {
        mean += a.sum[j] / a.samples / kCanonicalJoints;
        worst = std::max(worst, a.sum[j] / a.samples);
        mx = std::max(mx, a.max[j]);
        all_sum[j] += a.sum[j];
      }
      all_samples += a.samples;
      pass = pass && mean <= 5 && worst <= 12;
      char c[256];
      std::snprintf(c, sizeof c, "| %s | %d | %ld | %.5f | %.5f | %.5f |\n", k.c_str(), a.files, a.frames, mean, worst, mx);
      md += c;
      summary[k] = {{"files", a.files}, {"frames", a.frames}, {"mean_mm", mean}, {"worst_joint_mean_mm", worst}, {"max_mm", mx}};
    }
    double all_mean = 0, all_worst = 0;
    for (int j = 0; j < kCanonicalJoints; ++j) {
      all_mean += all_sum[j] / all_samples / kCanonicalJoints;
      all_worst = std::max(all_worst, all_sum[j] / all_samples);
    }
    // Consistency of the rest-pose alignment: one skeleton (Bandai) or one subject should give
    // the same A_j in every file; the spread is the twist/swing disagreement between files.
    md +=
        "\n## Rest-pose alignment spread across files\n\nPer joint, mean and max angle (degrees) between a "
        "file's alignment A_j and the chordal mean of its source. Large values mean the same source rotation "
        "becomes different canonical rotations in different files.\n\n| joint |";
    std::map<std::string, std::vector<const Imported*>> by_profile;
    for (const auto& x : im) by_profile[x.report.profile].push_back(&x);
    for (auto& [k, v] : by_profile) md += " " + k + " mean | " + k + " max |";
    md += "\n|---|";
    for (size_t k = 0; k < by_profile.size(); ++k) md += "---|---|";
    md += "\n";
    for (int j = 0; j < kCanonicalJoints; ++j) {
      md += "| " + canonical_body().names[j] + " |";
      for (auto& [k, v] : by_profile) {
        Quatd mean{0, 0, 0, 0};
        for (const Imported* x : v) {
          Quatd q = x->alignment[j];
          if (q.dot(v[0]->alignment[j]) < 0) q = q.negated();
          mean = {mean.w + q.w, mean.x + q.x, mean.y + q.y, mean.z + q.z};
        }
        mean = mean.normalized();
        double sum = 0, mx = 0;
        for (const Imported* x : v) {
          const double a = 2 * so3::geodesic_distance(x->alignment[j], mean) * 180 / M_PI;
          sum += a;
          mx = std::max(mx, a);
        }
        char c[64];
        std::snprintf(c, sizeof c, " %.1f | %.1f |", sum / v.size(), mx);
        md += c;
      }
      md += "\n";
    }
    char c[256];
    std::snprintf(c, sizeof c, "\nAll sources: mean over joints %.4f mm, worst joint mean %.4f mm. Floor met: %s.\n", all_mean, all_worst,
                  pass ? "yes" : "NO");
    md += c;
    summary["all"] = {{"mean_mm", all_mean}, {"worst_joint_mean_mm", all_worst}, {"floor_met", pass}};

    fs::create_directories(out_dir);
    io::write_file_atomic(out_dir + "/metrics.csv", csv);
    io::write_file_atomic(out_dir + "/summary.md", md);
    io::write_file_atomic(out_dir + "/config.json",
                          nlohmann::json({{"data", data}, {"files", files.size()}, {"summary", summary}}).dump(2) + "\n");
    std::fputs(md.c_str(), stdout);
    return pass ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "import_accuracy: error: %s\n", e.what());
    return 1;
  }
}
