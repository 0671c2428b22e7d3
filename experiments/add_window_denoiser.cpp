// Trains the window denoiser (host/training/window_denoiser_training.hpp) on the split's training
// part over the model's window prior and writes it into a copy of the model, the rest unchanged;
// provenance records the command, and OUT.window_denoiser.json holds that record alone.
// Usage: build/add_window_denoiser IN.h5 OUT.h5 [split=trials|disjoint] [steps=N] [hidden=H]
//        [layers=N] [batch=B] [stride=S] [lr=R] [sigma_min=S] [sigma_max=S] [mirror=0|1] [seed=N]
#include <cstdio>
#include <string>

#include "experiments/experiment_support.hpp"
#include "host/io/text_file.hpp"
#include "host/model/model.hpp"
#include "host/training/window_denoiser_training.hpp"

using namespace nrmf;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: add_window_denoiser IN.h5 OUT.h5 [key=value ...]\n");
    return 2;
  }
  WindowDenoiserTrainOptions o;
  if (!experiments::apply_overrides(argc, argv, 3, "add_window_denoiser",
                                    {{"steps", [&](double v) { o.steps = int(v); }},
                                     {"hidden", [&](double v) { o.hidden = int(v); }},
                                     {"layers", [&](double v) { o.layers = int(v); }},
                                     {"batch", [&](double v) { o.batch = int(v); }},
                                     {"stride", [&](double v) { o.stride = int(v); }},
                                     {"lr", [&](double v) { o.lr = v; }},
                                     {"sigma_min", [&](double v) { o.sigma_min = v; }},
                                     {"sigma_max", [&](double v) { o.sigma_max = v; }},
                                     {"mirror", [&](double v) { o.mirror = v != 0; }},
                                     {"seed", [&](double v) { o.seed = uint64_t(v); }}}))
    return 2;
  try {
    Model m = load_model(argv[1]);
    if (m.window_prior.empty()) throw Error(std::string(argv[1]) + " has no window prior to build the denoiser on");
    const auto trials = experiments::evaluation_trials(experiments::data_dir_arg(0, argv, 1));
    WindowDenoiserTrainReport report;
    m.window_denoiser = train_window_denoiser(trials, false, m.window_prior, o, &report, [](int step, int steps, double loss) {
      if (step % 250 == 0 || step == steps) std::fprintf(stderr, "step %d/%d  loss %.4f\n", step, steps, loss);
    });
    if (m.window_denoiser.empty()) throw Error("window denoiser: no training window");
    std::string command = std::string("build/add_window_denoiser ") + argv[1] + " " + argv[2];
    for (int i = 3; i < argc; ++i) command += std::string(" ") + argv[i];
    m.provenance["window_denoiser"] = {{"command", command},
                                       {"split", split_name(experiments::evaluation().split)},
                                       {"windows", report.windows},
                                       {"hidden", o.hidden},
                                       {"layers", o.layers},
                                       {"parameters", m.window_denoiser.params.size()},
                                       {"steps", o.steps},
                                       {"batch", o.batch},
                                       {"stride", o.stride},
                                       {"lr", o.lr},
                                       {"sigma", {o.sigma_min, o.sigma_max}},
                                       {"mirror", o.mirror},
                                       {"final_loss", report.loss},
                                       {"seconds", report.seconds}};
    save_model(m, argv[2]);
    io::write_file_atomic(std::string(argv[2]) + ".window_denoiser.json", m.provenance["window_denoiser"].dump(2) + "\n");
    std::printf("%s: window denoiser (%zu parameters) from %ld windows in %.0f s, loss %.4f\n", argv[2], m.window_denoiser.params.size(),
                report.windows, report.seconds, report.loss);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "add_window_denoiser: %s\n", e.what());
    return 1;
  }
}
