// AMASS motions (.npz: `poses` axis-angle SMPL+H/SMPL-X, `trans`, `betas`, and the frame rate as
// `mocap_framerate` or `mocap_frame_rate`) on the canonical body: Z-up to Y-up, resampled to 30 fps
// (docs/formats.md). The body's bone offsets come from a user-supplied skeleton: a BVH nrmf can
// import, or an SMPL-family model .npz (J_regressor, v_template, shapedirs) shaped by the file's betas.
#pragma once

#include <memory>
#include <string>

#include "host/io/npz.hpp"
#include "host/motion/motion.hpp"

namespace nrmf {

// The rest joints of the body, in the SMPL body frame (Y up), SMPL-22 order.
struct AmassBody {
  std::vector<Eigen::Vector3d> rest;  // from a BVH: fixed; from a model: for the file's betas
  bool from_model = false;
  std::vector<double> v_template, shapedirs, j_regressor;  // model only, flattened
  long vertices = 0, shape_dims = 0, regressor_rows = 0;

  // The 22 rest joint positions for these shape coefficients.
  std::vector<Eigen::Vector3d> joints(const std::vector<double>& betas) const;
};

// The body of a skeleton's rest pose (no shape model).
AmassBody amass_body_of(const Skeleton& skeleton);

// SKELETON.bvh (any BVH nrmf imports; its first frame's offsets) or SMPL.npz.
AmassBody read_amass_body(const std::string& path);
// read_amass_body once per path and process: a data set of AMASS files shares one body file.
std::shared_ptr<const AmassBody> cached_amass_body(const std::string& path);

// What the file said of itself (before resampling).
struct AmassSource {
  double fps = 0;
  int frames = 0;
};

// The inverse of amass_motion on the canonical body: an AMASS-style archive (float64 members
// root_orient (T,3) and pose_body (T,63) as axis-angles in SMPL order, poses (T,66) = both, trans
// (T,3) in AMASS's Z-up world, mocap_frame_rate, gender; betas when given) that SMPL pipelines
// read and `nrmf convert --skeleton` reads back to the same motion.
npz::Members amass_members(const Motion& m, const std::string& gender = "neutral", const std::vector<double>& betas = {});
// amass_members as the bytes of a deflated .npz (what --npz writes).
std::string amass_npz_bytes(const Motion& m);

Motion amass_motion(const npz::Members& file, const AmassBody& body, const std::string& source, AmassSource* info = nullptr);
Motion import_amass(const std::string& path, const AmassBody& body);

}  // namespace nrmf
