// Writes the Gaussian priors of the data's training split, the rotation prior
// (host/priors/rotation_prior.hpp) and the window prior (host/priors/window_prior.hpp), into a
// model file trained before `nrmf train` made them, its networks unchanged; provenance records
// it. --oracle-coverage: the validation trials too, as `nrmf train --oracle-coverage`
// (experiments/oracle_model.sh).
// Usage: build/add_rotation_prior MODEL.h5 [DATA] [--oracle-coverage]   (the shipped model: models/nrmf.h5)
#include <cstdio>
#include <string>

#include "experiments/experiment_support.hpp"
#include "host/model/model.hpp"
#include "host/priors/rotation_prior.hpp"
#include "host/priors/window_prior.hpp"

using namespace nrmf;

int main(int argc, char** argv) {
  const bool oracle = argc > 1 && std::string(argv[argc - 1]) == "--oracle-coverage";
  if (oracle) --argc;
  if (argc < 2) {
    std::fprintf(stderr, "usage: add_rotation_prior MODEL.h5 [DATA] [--oracle-coverage]\n");
    return 2;
  }
  try {
    const std::string data = experiments::data_dir_arg(argc, argv, 2);
    Model m = load_model(argv[1]);
    const auto trials = import_trials({data});
    StateSet states = collect_states(trials, false);
    if (oracle) append_states(states, collect_states(trials, true));
    m.rotation_prior = estimate_rotation_prior(states);
    const std::string command = std::string("build/add_rotation_prior ") + argv[1] + (oracle ? " --oracle-coverage" : "");
    m.provenance["rotation_prior"] = {{"command", command},
                                      {"training_states", states.rows},
                                      {"floor_deg", kRotationPriorFloor * 180 / M_PI},
                                      {"correlation", kRotationPriorCorrelation}};
    long windows = 0;
    m.window_prior = estimate_window_prior(trials, oracle, kWindowPriorLength, kWindowPriorRank, kWindowPriorStride, &windows);
    m.provenance["window_prior"] = {{"command", command}, {"windows", windows}, {"length", kWindowPriorLength}, {"rank", kWindowPriorRank}};
    save_model(m, argv[1]);
    std::printf("%s: rotation prior from %ld training states, window prior from %ld windows\n", argv[1], states.rows, windows);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "add_rotation_prior: error: %s\n", e.what());
    return 1;
  }
}
