// SMPL-family body models (SMPL, SMPL+H, SMPL-X as .npz with their sites' keys) and linear blend
// skinning as smplx's lbs() computes it: shape blend, joint regression, pose blend on the non-root
// joints' (R - I), rigid transforms down the tree, skinning weights (docs/benchmarks.md "Bodies").
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "host/motion/motion.hpp"

namespace nrmf {

struct SmplModel {
  std::string kind;  // "SMPL" (24 joints), "SMPL+H" (52), "SMPL-X" (55) or "SMPL-family (N joints)"
  long vertices = 0, joints = 0, shape_dims = 0, pose_basis = 0;
  std::vector<double> v_template;   // V x 3
  std::vector<double> shapedirs;    // V x 3 x shape_dims (SMPL-X: shape then expression columns)
  std::vector<double> posedirs;     // V x 3 x pose_basis, pose_basis = 9 (joints - 1)
  std::vector<double> j_regressor;  // joints x V
  std::vector<double> weights;      // V x joints
  std::vector<int> parents;         // joints; -1 for the root
  std::vector<int> faces;           // F x 3 vertex indices (empty when the file has no 'f')
};

// Throws nrmf::Error naming the file and key on a missing key, a wrong shape, a parent out of
// order, a face index out of range or a non-finite value; needs at least the 22 canonical joints
// in SMPL order (the first 22 parents equal the canonical body's).
SmplModel read_smpl_model(const std::string& path);
// Once per path and process (a benchmark's clips share one body file).
std::shared_ptr<const SmplModel> cached_smpl_model(const std::string& path);
bool is_smpl_model_path(const std::string& path);  // ends in .npz

// The shaped rest body for some betas (the first min(shape_dims, betas) columns; SMPL-X's
// expression columns stay at zero unless betas reach them).
struct SmplShape {
  std::vector<Eigen::Vector3d> vertices, joints;  // v_template + shapedirs betas; J_regressor of those
};
SmplShape shape_smpl(const SmplModel& model, const std::vector<double>& betas);

// The canonical skeleton whose rest joints are the shaped body's first 22 (offsets[0] zero, like
// amass_motion's): forward kinematics on it puts the joints where skinning does.
Skeleton smpl_skeleton(const SmplShape& shape);

// One pose: the first n <= joints local rotations (SMPL order; the rest identity, e.g. the hands
// of a 22-joint motion), the root joint placed at `pelvis` in the world the root rotation maps
// into. Vertices (V) and, when asked, the posed joints (joints) that the rigid transforms give.
std::vector<Eigen::Vector3d> skin_smpl(const SmplModel& model, const SmplShape& shape, const Quatd* local, int n,
                                       const Eigen::Vector3d& pelvis, std::vector<Eigen::Vector3d>* posed_joints = nullptr);

// Every frame of a motion on the canonical 22 joints (frames x V).
std::vector<Eigen::Vector3d> motion_vertices(const SmplModel& model, const SmplShape& shape, const Motion& m);

// Wavefront OBJ of `frames` frames' vertices (frames x V) and the model's faces (1-based indices):
// one frame as it is, several as one object per frame ("o frame_00000", ...), each with its faces.
std::string obj_bytes(const std::vector<Eigen::Vector3d>& vertices, const std::vector<int>& faces, const std::string& comment,
                      int frames = 1);

}  // namespace nrmf
