// Writes the motion library (host/priors/motion_library.hpp: every training trial's joints) into a
// model file trained before `nrmf train` made one, everything else unchanged; provenance records
// it. --oracle-coverage: the validation trials too, as `nrmf train --oracle-coverage`.
// Usage: build/add_motion_library MODEL.h5 [DATA] [--oracle-coverage]   (the shipped model: models/nrmf.h5)
#include <cstdio>
#include <string>

#include "experiments/experiment_support.hpp"
#include "host/model/model.hpp"
#include "host/priors/motion_library.hpp"

using namespace nrmf;

int main(int argc, char** argv) {
  const bool oracle = argc > 1 && std::string(argv[argc - 1]) == "--oracle-coverage";
  if (oracle) --argc;
  if (argc < 2) {
    std::fprintf(stderr, "usage: add_motion_library MODEL.h5 [DATA] [--oracle-coverage]\n");
    return 2;
  }
  try {
    const std::string data = experiments::data_dir_arg(argc, argv, 2);
    Model m = load_model(argv[1]);
    long frames = 0;
    const MotionClips clips = training_clips(import_trials({data}), oracle, &frames);
    const long n = long(clips.size());
    m.motion_library = std::make_shared<MotionLibrary>(clips);
    m.provenance["motion_library"] = {
        {"command", std::string("build/add_motion_library ") + argv[1] + (oracle ? " --oracle-coverage" : "")},
        {"clips", n},
        {"frames", frames}};
    save_model(m, argv[1]);
    std::printf("%s: motion library of %ld clips, %ld frames\n", argv[1], n, frames);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "add_motion_library: error: %s\n", e.what());
    return 1;
  }
}
