// Import pipeline: select frames, source FK, alignment, retarget, resample (DESIGN §3).
#include "host/import/import.hpp"

#include "host/import/amass.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "host/import/resample.hpp"
#include "host/import/retarget.hpp"
#include "kernels/error.hpp"

namespace nrmf {

using Eigen::Vector3d;

nlohmann::json ImportReport::to_json() const {
  auto ranges = [](const std::vector<FrameRange>& r) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& x : r) a.push_back({x.first, x.last});
    return a;
  };
  return {{"source", source},
          {"profile", profile},
          {"source_fps", source_fps},
          {"source_frames", source_frames},
          {"dropped_synthetic", synthetic},
          {"dropped_dropout", dropout},
          {"frozen_source_frames", ranges(frozen_source)},
          {"frozen_frames", ranges(frozen)},
          {"reference_frame", reference_frame},
          {"hinge_twist_rad", hinge_twist},
          {"frames", frames},
          {"fps", kInternalFps}};
}

double snapped_frame_time(double frame_time) {
  // BVH writers round the frame time (0.0333333 for 30 fps); left as is, sample times drift from
  // the exact output grid by microseconds per second and every output frame needs interpolation.
  const double fps = 1.0 / frame_time, whole = std::round(fps);
  return whole >= 1 && std::abs(fps - whole) < 1e-3 * whole ? 1.0 / whole : frame_time;
}

Imported import_bvh(const bvh::File& f, const std::string& source, bool derive_alignment, const SourceProfile* map) {
  if (map) require_mapped_joints(f, *map, source);
  const SourceProfile p = map ? *map : detect_profile(f, source, derive_alignment);
  const int pelvis = f.index_of(p.map[0].joint);
  FrameSelection sel = select_frames(f, pelvis);
  if (sel.keep.size() < 1) throw Error(source + ": no motion frames left after dropping synthetic and dropout frames");

  SourceFk fk = source_fk(f, sel.keep, p.metres_per_unit);
  rotate_world(fk, p.axes);
  Imported out;
  out.report.source = source;
  out.report.profile = p.name;
  const double frame_time = snapped_frame_time(f.frame_time);
  out.report.source_fps = 1.0 / frame_time;
  out.report.source_frames = f.frames;
  out.report.synthetic = sel.synthetic;
  out.report.dropout = sel.dropout;
  out.report.frozen_source = sel.frozen;

  const std::vector<Vector3d> mapped = mapped_positions(p, f, fk);
  SourceFk ref;
  if (p.reference == ReferencePose::NeutralFrame) {
    const int i = most_neutral_frame(mapped, fk.frames);
    out.report.reference_frame = sel.keep[i];
    ref = source_fk(f, {sel.keep[i]}, p.metres_per_unit);
  } else {
    ref = source_rest_fk(f, p.metres_per_unit);
  }
  rotate_world(ref, p.axes);
  const Retargeted rt = retarget(p, f, fk, ref);

  std::vector<double> times(sel.keep.size());
  for (size_t i = 0; i < times.size(); ++i) times[i] = sel.keep[i] * frame_time;
  const Resampled rs = resample(times, rt.root, rt.local, kCanonicalJoints, kInternalFps);

  out.alignment = rt.alignment;
  out.profile = p;
  out.start_time = times[0];
  for (int j = 0; j < kCanonicalJoints; ++j)
    if (rt.hinge_twist[j] != 0) out.report.hinge_twist[canonical_body().names[j]] = rt.hinge_twist[j];
  Motion& m = out.motion;
  m.skeleton = rt.skeleton;
  m.fps = kInternalFps;
  m.frames = int(rs.times.size());
  m.root = rs.root;
  m.local = rs.local;
  out.report.frames = m.frames;

  const int J = kCanonicalJoints;
  for (int k = 0; k < m.frames; ++k) {
    const int lo = rs.lower[k];
    const double w = rs.weight[k];
    const int hi = w > 0 ? lo + 1 : lo;
    out.exact.push_back(w == 0);
    for (int j = 0; j < J; ++j) out.source_positions.push_back((1 - w) * mapped[size_t(lo) * J + j] + w * mapped[size_t(hi) * J + j]);
  }
  for (const FrameRange& r : sel.frozen) {
    FrameRange o{-1, -1};
    for (int k = 0; k < m.frames; ++k) {
      const double src = rs.times[k] / frame_time;
      if (src >= r.first - 1e-6 && src <= r.last + 1e-6) {
        if (o.first < 0) o.first = k;
        o.last = k;
      }
    }
    if (o.first >= 0) out.report.frozen.push_back(o);
  }
  return out;
}

Imported import_file(const std::string& path, bool derive_alignment, const std::string& amass_skeleton, const std::string& joint_map) {
  if (path.size() > 4 && path.compare(path.size() - 4, 4, ".npz") == 0) {
    if (amass_skeleton.empty())
      throw Error(path + ": AMASS files carry no bone lengths; name the body with --skeleton BODY.bvh or SMPL_MODEL.npz");
    Imported im;
    AmassSource src;
    im.motion = amass_motion(npz::read(path), *cached_amass_body(amass_skeleton), path, &src);
    im.report.source = path;
    im.report.profile = "amass";
    im.report.source_fps = src.fps;
    im.report.source_frames = src.frames;
    im.report.frames = im.motion.frames;
    return im;
  }
  if (!joint_map.empty()) {
    const SourceProfile map = read_joint_map(joint_map);
    return import_bvh(bvh::read(path), path, derive_alignment, &map);
  }
  return import_bvh(bvh::read(path), path, derive_alignment);
}

}  // namespace nrmf
