// Writes the rotation prior (host/fields/rotation_prior.hpp) of the data's training split into a
// model file trained before `nrmf train` made one, its networks unchanged; provenance records it.
// Usage: build/add_rotation_prior MODEL.h5 [DATA]   (the shipped model: models/nrmf.h5)
#include <cstdio>

#include "experiments/experiment_support.hpp"
#include "host/fields/model.hpp"
#include "host/fields/rotation_prior.hpp"

using namespace nrmf;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: add_rotation_prior MODEL.h5 [DATA]\n");
    return 2;
  }
  try {
    const std::string data = experiments::data_dir_arg(argc, argv, 2);
    Model m = load_model(argv[1]);
    const StateSet states = collect_states(import_trials({data}), false);
    m.rotation_prior = estimate_rotation_prior(states);
    m.provenance["rotation_prior"] = {{"command", std::string("build/add_rotation_prior ") + argv[1]},
                                      {"training_states", states.rows},
                                      {"floor_deg", kRotationPriorFloor * 180 / M_PI}};
    save_model(m, argv[1]);
    std::printf("%s: rotation prior from %ld training states\n", argv[1], states.rows);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "add_rotation_prior: error: %s\n", e.what());
    return 1;
  }
}
