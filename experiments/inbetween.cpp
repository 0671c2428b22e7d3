// Experiment: in-betweening (issue 5, LaFAN1-style protocol on our validation split): per window
// 10 context frames, a gap of G frames, one target frame after it; G in {5, 15, 30, 45}. L2P:
// mean over gap frames of the L2 norm of the stacked global joint positions' error (m); L2Q: the
// same for stacked global quaternions (each aligned to the ground truth's hemisphere). Rows:
// zero-velocity (hold), SLERP/LERP, NRMF (SLERP refined by the priors). NPSS is not computed yet.
// Usage: build/inbetween_experiment [WINDOWS] [DATA_DIR] [RESULTS_DIR]
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "experiment_support.hpp"
#include "host/dataset/dataset.hpp"
#include "host/io/text_file.hpp"
#include "host/tto/inbetween.hpp"

using namespace nrmf;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {

struct Score {
  double l2p = 0, l2q = 0, seconds = 0;
  int n = 0;
};

void score(const Motion& pred, const Motion& gt, int start, int end, double seconds, Score& s) {
  const int J = gt.joints();
  const auto P = pred.joint_positions(), G = gt.joint_positions();
  std::vector<Quatd> qp(size_t(gt.frames) * J), qg(size_t(gt.frames) * J);
  std::vector<Vector3d> tmp(size_t(gt.frames) * J);
  forward_kinematics(pred.skeleton, pred.frames, pred.root.data(), pred.local.data(), tmp.data(), qp.data());
  forward_kinematics(gt.skeleton, gt.frames, gt.root.data(), gt.local.data(), tmp.data(), qg.data());
  double l2p = 0, l2q = 0;
  for (int t = start; t < end; ++t) {
    double ep = 0, eq = 0;
    for (int j = 0; j < J; ++j) {
      ep += (P[size_t(t) * J + j] - G[size_t(t) * J + j]).squaredNorm();
      Quatd a = qp[size_t(t) * J + j];
      const Quatd& b = qg[size_t(t) * J + j];
      if (a.dot(b) < 0) a = a.negated();
      eq += (a.w - b.w) * (a.w - b.w) + (a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z);
    }
    l2p += std::sqrt(ep), l2q += std::sqrt(eq);
  }
  s.l2p += l2p / (end - start), s.l2q += l2q / (end - start), s.seconds += seconds, ++s.n;
}

}  // namespace

int main(int argc, char** argv) {
  const int max_windows = argc > 1 ? std::atoi(argv[1]) : 24;
  const std::string data = experiments::data_dir_arg(argc, argv, 2);
  const std::string out_dir = experiments::arg_or(argc, argv, 3, "results/inbetween");
  try {
    const Model model = load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
    const auto trials = import_trials({data});
    std::vector<const Motion*> clips;
    for (const auto& t : trials)
      if (t.validation && t.imported.motion.frames >= 65 && int(clips.size()) < max_windows) clips.push_back(&t.imported.motion);
    const int gaps[] = {5, 15, 30, 45};
    const char* names[] = {"zero-velocity", "SLERP / LERP", "NRMF"};
    std::string md = "# In-betweening (validation split)\n\nCommand: `build/inbetween_experiment " + std::to_string(max_windows) +
                     "`. " + std::to_string(clips.size()) +
                     " windows (the first frames of each validation trial with at least 65 frames): 10 context frames, the "
                     "gap, one target frame. L2P in metres (stacked 22 x 3 global positions), L2Q on stacked global "
                     "quaternions; both averaged over the gap frames, then over windows. NPSS: not computed yet. NRMF "
                     "options: the defaults of `tto::InbetweenOptions`.\n\n"
                     "| gap | method | L2P | L2Q | runtime per clip (s) |\n|---|---|---|---|---|\n";
    std::string csv = "gap,method,l2p,l2q,seconds\n";
    for (int G : gaps) {
      Score s[3];
      for (const Motion* full : clips) {
        Motion gt = *full;
        gt.frames = 10 + G + 1;
        gt.root.resize(gt.frames);
        gt.local.resize(size_t(gt.frames) * gt.joints());
        const int start = 10, end = 10 + G;
        for (int k = 0; k < 3; ++k) {
          const auto t0 = std::chrono::steady_clock::now();
          const Motion pred = k == 0 ? tto::hold_inbetween(gt, start, end)
                              : k == 1 ? tto::slerp_inbetween(gt, start, end)
                                       : tto::nrmf_inbetween(model, gt, start, end, tto::InbetweenOptions{});
          score(pred, gt, start, end, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), s[k]);
        }
      }
      for (int k = 0; k < 3; ++k) {
        char line[256];
        std::snprintf(line, sizeof line, "| %d | %s | %.4f | %.4f | %.3f |\n", G, names[k], s[k].l2p / s[k].n, s[k].l2q / s[k].n, s[k].seconds / s[k].n);
        md += line;
        std::snprintf(line, sizeof line, "%d,%s,%.6f,%.6f,%.4f\n", G, names[k], s[k].l2p / s[k].n, s[k].l2q / s[k].n, s[k].seconds / s[k].n);
        csv += line;
      }
      std::fprintf(stderr, "gap %d done\n", G);
    }
    fs::create_directories(out_dir);
    io::write_file_atomic(out_dir + "/summary.md", md);
    io::write_file_atomic(out_dir + "/metrics.csv", csv);
    io::write_file_atomic(out_dir + "/config.json", nlohmann::json({{"windows", clips.size()}, {"context", 10}, {"gaps", {5, 15, 30, 45}}, {"data", data}}).dump(2) + "\n");
    std::fputs(md.c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "inbetween_experiment: error: %s\n", e.what());
    return 1;
  }
}
