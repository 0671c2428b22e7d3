// Experiment: denoising (issue 5, HuMoR/NRMF protocol on our validation split): 90-frame windows
// at 30 fps, i.i.d. N(0, 4 cm) on every coordinate of the 22 joints; MPJPE (mm) and acceleration
// error (m/s^2, a = (x_{t+1} - 2 x_t + x_{t-1}) fps^2) in global coordinates; rows: noisy input,
// Gaussian smoothing (width tuned here, on validation), IK only, data + smoothness, Stage I
// (pose prior), full NRMF (Stage I + II).
// Usage: build/denoise_experiment [WINDOWS] [DATA_DIR] [RESULTS_DIR] [key=value ...]
//   keys override tto::DenoiseOptions of the NRMF rows: w_pose, w_velocity, w_acceleration,
//   w_smooth, stage1, stage2, lr_rotation, lr_root (the weight search is done with these).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>

#include "experiment_support.hpp"
#include "host/dataset/dataset.hpp"
#include "host/io/text_file.hpp"
#include "host/tto/denoise.hpp"
#include "host/tto/smoothing.hpp"

using namespace nrmf;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {

constexpr int J = kCanonicalJoints, W = 90;

struct Row {
  double mpjpe = 0, acc = 0, seconds = 0;
  int n = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const int max_windows = argc > 1 ? std::atoi(argv[1]) : 24;
  const std::string data = experiments::data_dir_arg(argc, argv, 2);
  const std::string out_dir = experiments::arg_or(argc, argv, 3, "results/denoise");
  tto::DenoiseOptions tuned;
  for (int i = 4; i < argc; ++i) {
    const std::string kv = argv[i];
    const auto eq = kv.find('=');
    const std::string k = kv.substr(0, eq);
    const double x = std::atof(kv.substr(eq + 1).c_str());
    if (k == "w_pose") tuned.w_pose = x;
    else if (k == "w_velocity") tuned.w_velocity = x;
    else if (k == "w_acceleration") tuned.w_acceleration = x;
    else if (k == "w_smooth") tuned.w_smooth = x;
    else if (k == "stage1") tuned.stage1_iterations = int(x);
    else if (k == "stage2") tuned.stage2_iterations = int(x);
    else if (k == "lr_rotation") tuned.lr_rotation = x;
    else if (k == "lr_root") tuned.lr_root = x;
    else if (k == "init_sigma") tuned.init_sigma = x;
    else {
      std::fprintf(stderr, "denoise_experiment: unknown option '%s'\n", k.c_str());
      return 2;
    }
  }
  try {
    const Model model = load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
    const auto trials = import_trials({data});
    const std::vector<std::vector<Vector3d>> gts = experiments::validation_windows(trials, W, max_windows);
    std::map<std::string, Row> rows;
    std::vector<std::string> order = {"noisy input", "gaussian smoothing (best sigma)", "IK to smoothed joints (the initialisation)", "data + smoothness (no prior)",
                                      "Stage I (data + pose prior)", "NRMF (Stage I + II)"};
    const std::vector<double> sigmas = {1.0, 1.5, 2.0, 3.0, 4.0};
    std::vector<Row> smooth(sigmas.size());
    for (size_t w = 0; w < gts.size(); ++w) {
      std::mt19937_64 rng(1000 + w);
      std::normal_distribution<double> n(0, 0.04);
      std::vector<Vector3d> y = gts[w];
      for (auto& p : y) p += Vector3d(n(rng), n(rng), n(rng));
      auto add = [&](const std::string& name, const std::vector<Vector3d>& pred, double sec) {
        Row& r = rows[name];
        r.mpjpe += experiments::mpjpe_mm(pred, gts[w]), r.acc += experiments::acc_error(pred, gts[w], W, J), r.seconds += sec, ++r.n;
      };
      add("noisy input", y, 0);
      for (size_t k = 0; k < sigmas.size(); ++k) {
        const auto s = tto::gaussian_smooth(y, W, J, sigmas[k]);
        smooth[k].mpjpe += experiments::mpjpe_mm(s, gts[w]), smooth[k].acc += experiments::acc_error(s, gts[w], W, J), ++smooth[k].n;
      }
      auto run = [&](const std::string& name, tto::DenoiseOptions o) {
        const auto t0 = std::chrono::steady_clock::now();
        const auto r = tto::denoise(model, y, W, o);
        add(name, r.joints, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      };
      tto::DenoiseOptions ik = tuned;
      ik.use_priors = false, ik.stage1_iterations = 0, ik.stage2 = false;
      run("IK to smoothed joints (the initialisation)", ik);
      tto::DenoiseOptions ds = tuned;
      ds.use_priors = false, ds.stage2 = false;
      run("data + smoothness (no prior)", ds);
      tto::DenoiseOptions s1 = tuned;
      s1.stage2 = false;
      run("Stage I (data + pose prior)", s1);
      run("NRMF (Stage I + II)", tuned);
      std::fprintf(stderr, "window %zu/%zu done\n", w + 1, gts.size());
    }
    size_t best = 0;
    for (size_t k = 1; k < sigmas.size(); ++k)
      if (smooth[k].mpjpe < smooth[best].mpjpe) best = k;
    rows["gaussian smoothing (best sigma)"] = smooth[best];
    std::string md = "# Denoising (validation split)\n\nCommand: `build/denoise_experiment " + std::to_string(max_windows) +
                     "`. Protocol: " + std::to_string(gts.size()) +
                     " windows of 90 frames (the first 90 frames of each validation trial), N(0, 4 cm) i.i.d. on every "
                     "coordinate of the 22 joints, metrics in global coordinates. Gaussian smoothing: best of sigma = 1, 1.5, "
                     "2, 3, 4 frames by MPJPE on these windows (sigma = " + std::to_string(sigmas[best]).substr(0, 4) +
                     "). NRMF options: w_pose " + std::to_string(tuned.w_pose) + ", w_velocity " + std::to_string(tuned.w_velocity) +
                     ", w_acceleration " + std::to_string(tuned.w_acceleration) + ", w_smooth " + std::to_string(tuned.w_smooth) +
                     ", init_sigma " + std::to_string(tuned.init_sigma) + ", iterations " + std::to_string(tuned.stage1_iterations) + " + " + std::to_string(tuned.stage2_iterations) + ".\n\n"
                     "| method | MPJPE (mm) | Acc Err (m/s^2) | runtime per clip (s) |\n|---|---|---|---|\n";
    std::string csv = "method,mpjpe_mm,acc_err,seconds\n";
    for (const auto& name : order) {
      const Row& r = rows[name];
      char line[256];
      std::snprintf(line, sizeof line, "| %s | %.2f | %.2f | %.3f |\n", name.c_str(), r.mpjpe / r.n, r.acc / r.n, r.seconds / r.n);
      md += line;
      std::snprintf(line, sizeof line, "%s,%.4f,%.4f,%.4f\n", name.c_str(), r.mpjpe / r.n, r.acc / r.n, r.seconds / r.n);
      csv += line;
    }
    fs::create_directories(out_dir);
    io::write_file_atomic(out_dir + "/summary.md", md);
    io::write_file_atomic(out_dir + "/metrics.csv", csv);
    io::write_file_atomic(out_dir + "/config.json", nlohmann::json({{"windows", gts.size()}, {"frames", W}, {"noise_m", 0.04}, {"data", data}}).dump(2) + "\n");
    std::fputs(md.c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "denoise_experiment: error: %s\n", e.what());
    return 1;
  }
}
