// 3DPW as `nrmf benchmark fit2d` reads it (docs/benchmarks.md "3DPW"): the sequence files
// converted once from their Python 2 pickles by scripts/convert_3dpw.py (a restricted unpickler),
// each person's SMPL ground truth through a body model, OpenPose COCO-18 keypoints mapped onto the
// canonical joints, and one camera per frame; all in a world turned so the cameras' mean image-up
// is +Y.
#pragma once

#include <string>
#include <vector>

#include "host/io/camera.hpp"
#include "host/import/smpl_model.hpp"

namespace nrmf::benchmark {

// The .npz sequences of a 3DPW folder: DIR/sequenceFiles/<split>/*.pkl (converted into
// `cache_dir` by scripts/convert_3dpw.py when newer than their .npz), DIR/*.pkl alike, or a folder
// of converted .npz. Sorted by name; throws nrmf::Error with the converter's line on a bad pickle.
std::vector<std::string> threedpw_sequence_files(const std::string& dir, const std::string& split, const std::string& cache_dir);

struct ThreedpwPerson {
  int gender = 0;  // 0 unknown / neutral, 1 male, 2 female
  std::vector<double> betas;
  std::vector<Eigen::Vector3d> joints;  // frames x 22: the truth (SMPL's first 22 joints), turned world
  std::vector<Quatd> local;             // frames x 24: the truth's SMPL rotations (3DPW's world)
  std::vector<Eigen::Vector3d> pelvis;  // frames: its root joint (3DPW's world)
  std::vector<double> keypoints;        // frames x 22 x 3: poses2d as canonical keypoints
  std::vector<bool> valid;              // campose_valid and more than 6 keypoints above 0.3 (VIBE's filter)
  SmplShape shape;                      // the truth's betas on the body model
};
struct ThreedpwSequence {
  std::string name;
  int frames = 0;
  std::vector<Camera> cameras;                         // per frame, world (turned) -> camera
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();  // 3DPW's world -> the turned world
  std::vector<ThreedpwPerson> persons;
};
// Throws nrmf::Error naming the file and key on a missing key or a wrong shape.
ThreedpwSequence read_threedpw_sequence(const std::string& npz_path, const SmplModel& body);

// The truth's mesh at one frame, in the turned world (computed when scored: a sequence's meshes
// would not fit in memory).
std::vector<Eigen::Vector3d> threedpw_vertices(const SmplModel& body, const ThreedpwSequence& s, const ThreedpwPerson& p, int frame);

// The rotation taking the cameras' mean image-up direction (-y of each camera, in the world) onto +Y.
Eigen::Matrix3d upright_from_cameras(const std::vector<Eigen::Matrix3d>& world_to_camera);

}  // namespace nrmf::benchmark
