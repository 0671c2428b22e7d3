// A canonical result put back on the rig it was imported from (DESIGN §3, the inverse of the
// rest-pose alignment): source globals = canonical globals times the alignment's inverse.
#pragma once

#include "host/import/import.hpp"

namespace nrmf {

struct RigOutput {
  bvh::File file;               // the source's joints, hierarchy, offsets, channels and frame rate
  double worst_residual_m = 0;  // largest distance of a mapped joint from the result's
  int worst_joint = -1;         // canonical joint of that distance
};

struct RigOutOptions {
  // The result is a motion of its own (generate, fit2d) rather than the source clip changed: it
  // gets as many frames as its span holds at the source's rate, from time 0, and the unmapped
  // joints take the source's first frame.
  bool new_motion = false;
  // Source frames at result times outside (changed_from, changed_to) keep the source's channels
  // (in-betweening: the known frames stay the source's, at its own rate).
  double changed_from = -1e300, changed_to = 1e300;
};

// `result`: a canonical motion on the imported body, its frame 0 at the import's start time and
// at any frame rate. Mapped joints take the result's rotations, the root its translation;
// unmapped joints (fingers, twist bones, toes beyond the map) keep the source's own channels, as
// do joints without three rotation channels.
RigOutput onto_source_rig(const bvh::File& source, const Imported& imported, const Motion& result, const RigOutOptions& o = {});

}  // namespace nrmf
