// Writes the trajectory field's windows (canonical positions, trajectory_features' layout) of the
// split's parts as .npy, for prototyping window models outside nrmf: PREFIX_train.npy (training
// part, every `stride` frames, no mirrors), PREFIX_tune.npy and PREFIX_test.npy (held-out parts).
// Usage: build/dump_windows PREFIX [split=disjoint] [stride=2] [held_stride=10] [length=21]
#include <cstdio>

#include "experiments/experiment_support.hpp"
#include "host/io/npy.hpp"
#include "host/priors/window_prior.hpp"
#include "kernels/priors/trajectory_field.hpp"

using namespace nrmf;

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  int stride = 2, held_stride = 10, length = 21;
  if (!experiments::apply_overrides(argc, argv, 2, "dump_windows",
                                    {{"stride", [&](double v) { stride = int(v); }},
                                     {"held_stride", [&](double v) { held_stride = int(v); }},
                                     {"length", [&](double v) { length = int(v); }}}))
    return 2;
  const auto trials = experiments::evaluation_trials(experiments::data_dir_arg(0, argv, 1));
  const int D = length * kCanonicalJoints * 3;
  for (Part part : {Part::Train, Part::Tune, Part::Test}) {
    std::vector<float> rows;
    long n = 0;
    for (const Trial& t : trials) {
      if (t.part != part) continue;
      const Motion& m = t.imported.motion;
      if (m.joints() != kCanonicalJoints || m.frames < length) continue;
      const auto pos = m.joint_positions();
      for (const WindowFrame& f :
           window_frames(length, kCanonicalJoints, pos.data(), m.frames, part == Part::Train ? stride : held_stride)) {
        bool frozen = false;
        for (int l = 0; l < length && !frozen; ++l) frozen = t.frozen[size_t(f.start + l)];
        if (frozen) continue;
        rows.resize(size_t(n + 1) * D);
        trajectory_features(length, kCanonicalJoints, f, pos.data(), &rows[size_t(n) * D]);
        ++n;
      }
    }
    npy::Array a;
    a.shape = {n, D};
    a.data.assign(rows.begin(), rows.end());
    const std::string name = std::string(argv[1]) + (part == Part::Train ? "_train" : part == Part::Tune ? "_tune" : "_test") + ".npy";
    npy::write(a, name);
    std::printf("%s: %ld windows\n", name.c_str(), n);
  }
  return 0;
}
