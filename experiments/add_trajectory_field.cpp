// Trains the trajectory field (host/training/trajectory_training.hpp) on the split's training
// part and writes it into a copy of a model, the rest unchanged; provenance records the command,
// and OUT.trajectory.json holds that record alone (results/fields/trajectory*.json).
// Usage: build/add_trajectory_field IN.h5 OUT.h5 [split=trials|disjoint] [steps=N] [length=L]
//        [batch=B] [sigma_min=S] [sigma_max=S] [smooth_share=P] [mirror=0|1] [seed=N] [lr=R]
//        [score=W] [score_step=S] [continue=1]   (continue: fine-tune IN's trajectory field)
#include <cstdio>
#include <string>

#include "experiments/experiment_support.hpp"
#include "host/io/text_file.hpp"
#include "host/model/model.hpp"
#include "host/training/trajectory_training.hpp"

using namespace nrmf;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: add_trajectory_field IN.h5 OUT.h5 [key=value ...]\n");
    return 2;
  }
  TrajectoryTrainOptions o;
  o.train.steps = 6000;
  o.train.batch_noisy = o.train.batch_clean = 1024;
  int batch = 2048;
  bool continue_field = false;  // continue=1: from IN's trajectory field
  if (!experiments::apply_overrides(argc, argv, 3, "add_trajectory_field",
                                    {{"steps", [&](double v) { o.train.steps = int(v); }},
                                     {"length", [&](double v) { o.length = int(v); }},
                                     {"batch", [&](double v) { batch = int(v); }},
                                     {"sigma_min", [&](double v) { o.sigma_min = v; }},
                                     {"sigma_max", [&](double v) { o.sigma_max = v; }},
                                     {"smooth_share", [&](double v) { o.smooth_share = v; }},
                                     {"mirror", [&](double v) { o.mirror = v != 0; }},
                                     {"stride", [&](double v) { o.stride = int(v); }},
                                     {"seed", [&](double v) { o.train.seed = uint64_t(v); }},
                                     {"lr", [&](double v) { o.train.lr_max = v; }},
                                     {"score", [&](double v) { o.train.score_weight = v; }},
                                     {"score_step", [&](double v) { o.train.score_step = v; }},
                                     {"continue", [&](double v) { continue_field = v != 0; }}}))
    return 2;
  o.train.batch_noisy = batch / 2, o.train.batch_clean = batch - batch / 2;
  try {
    Model m = load_model(argv[1]);
    const auto trials = experiments::evaluation_trials(experiments::data_dir_arg(0, argv, 1));
    TrajectoryTrainReport report;
    const TrajectoryField start = m.trajectory;
    if (continue_field) {
      if (start.empty()) throw Error(std::string(argv[1]) + " has no trajectory field to continue from");
      o.start = &start;
    }
    m.trajectory = train_trajectory_field(trials, false, o, &report, [](int step, int steps, double l1, double clean) {
      if (step % 250 == 0 || step == steps) std::fprintf(stderr, "step %d/%d  L1 %.5f  clean %.5f\n", step, steps, l1, clean);
    });
    if (m.trajectory.empty()) throw Error("trajectory field: no training trial has a window of " + std::to_string(o.length) + " frames");
    std::string command = std::string("build/add_trajectory_field ") + argv[1] + " " + argv[2];
    for (int i = 3; i < argc; ++i) command += std::string(" ") + argv[i];
    m.provenance["trajectory_field"] = {
        {"command", command},
        {"split", split_name(experiments::evaluation().split)},
        {"windows", report.windows},
        {"length", o.length},
        {"parameters", m.trajectory.net.param_count()},
        {"steps", o.train.steps},
        {"batch", batch},
        {"sigma", {o.sigma_min, o.sigma_max}},
        {"smooth_share", o.smooth_share},
        {"mirror", o.mirror},
        {"final_l1", report.stats.l1},
        {"final_clean", report.stats.clean},
        {"score_weight", o.train.score_weight},
        {"score_step", o.train.score_step},
        {"continued_from", continue_field ? m.provenance.value("trajectory_field", nlohmann::json()) : nlohmann::json()},
        {"final_score", report.stats.score},
        {"seconds", report.stats.seconds}};
    save_model(m, argv[2]);
    io::write_file_atomic(std::string(argv[2]) + ".trajectory.json", m.provenance["trajectory_field"].dump(2) + "\n");
    std::printf("%s: trajectory field (%zu parameters) from %ld windows in %.0f s, L1 %.5f m, score loss %.4f\n", argv[2],
                m.trajectory.net.param_count(), report.windows, report.stats.seconds, report.stats.l1, report.stats.score);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "add_trajectory_field: error: %s\n", e.what());
    return 1;
  }
}
