// A tiny 3DPW tree in the real layout (docs/benchmarks.md "Fixtures"): sequenceFiles/test/*.pkl
// in 3DPW's keys, pickled with protocol 2 by tests/scripts/write_3dpw_pickles.py from the motions
// here: SMPL parameters in a Z-up world, a camera orbiting each person (image up = world +Z),
// COCO-18 keypoints projected from the truth, a few frames without a camera pose or a detection.
#pragma once

#include <filesystem>
#include <string>

#include "amass_fixture.hpp"
#include "host/import/smpl_model.hpp"
#include "host/io/camera.hpp"

namespace nrmf::test {

struct ThreedpwTree {
  std::filesystem::path root, body, raw;  // root: the 3DPW folder; raw: the .npz the pickles come from
};

// Orbiting cameras in a Z-up world round `centre`, 5 m away, looking at it level.
inline std::vector<Camera> orbit_cameras(const Eigen::Vector3d& centre, int frames) {
  std::vector<Camera> out;
  for (int k = 0; k < frames; ++k) {
    const double a = 0.3 + 0.004 * k;
    const Eigen::Vector3d C = centre + Eigen::Vector3d(5 * std::cos(a), 5 * std::sin(a), 0.2);
    const Eigen::Vector3d z = (centre - C).normalized(), up(0, 0, 1);
    const Eigen::Vector3d y = -(up - up.dot(z) * z).normalized(), x = y.cross(z);
    Camera c;
    c.fx = c.fy = 1500, c.cx = 540, c.cy = 960, c.width = 1080, c.height = 1920;
    c.R.row(0) = x.transpose(), c.R.row(1) = y.transpose(), c.R.row(2) = z.transpose();
    c.t = -c.R * C;
    out.push_back(c);
  }
  return out;
}

// The truth's SMPL joints (frames x 24) in the Z-up world: what the benchmark computes from the pickle.
inline std::vector<Eigen::Vector3d> smpl_truth_joints(const SmplModel& body, const npy::Array& poses, const npy::Array& trans,
                                                      const std::vector<double>& betas) {
  const SmplShape shape = shape_smpl(body, betas);
  std::vector<Eigen::Vector3d> out, joints;
  std::vector<Quatd> local(24);
  for (long k = 0; k < poses.shape[0]; ++k) {
    for (int j = 0; j < 24; ++j) {
      const double* a = &poses.data[size_t(k * 72 + 3 * j)];
      local[size_t(j)] = so3::exp_quat(Eigen::Vector3d(a[0], a[1], a[2]));
    }
    const Eigen::Vector3d pelvis =
        shape.joints[0] + Eigen::Vector3d(trans.data[size_t(3 * k)], trans.data[size_t(3 * k + 1)], trans.data[size_t(3 * k + 2)]);
    skin_smpl(body, shape, local.data(), 24, pelvis, &joints);
    out.insert(out.end(), joints.begin(), joints.end());
  }
  return out;
}

// One person's 3DPW entries from a motion of at least `frames` frames.
inline void threedpw_person(npz::Members& raw, int p, const Motion& m, int frames, const SmplModel& body, const std::vector<double>& betas,
                            int gender, const std::vector<Camera>* cams_in, std::vector<Camera>& cams) {
  Motion w = m;
  w.frames = frames;
  w.root.resize(size_t(frames));
  w.local.resize(size_t(frames) * m.joints());
  // Every person near the origin (the second of a sequence a metre aside), facing the cameras.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& r : w.root) mean += r / frames;
  for (auto& r : w.root) r += Eigen::Vector3d(p, 0, 0) - Eigen::Vector3d(mean.x(), 0, mean.z());
  const npz::Members a = amass_members(on_canonical_rest(w), "neutral", betas);
  const npy::Array p66 = npy::parse(a.at("poses"), "poses"), trans = npy::parse(a.at("trans"), "trans");
  npy::Array poses{{frames, 72}, {}};
  for (int k = 0; k < frames; ++k) {
    poses.data.insert(poses.data.end(), p66.data.begin() + k * 66, p66.data.begin() + (k + 1) * 66);
    poses.data.insert(poses.data.end(), 6, 0.0);
  }
  const std::vector<Eigen::Vector3d> G = smpl_truth_joints(body, poses, trans, betas);
  if (cams_in) {
    cams = *cams_in;
  } else {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (int k = 0; k < frames; ++k) centre += G[size_t(k) * 24] / frames;
    cams = orbit_cameras(centre, frames);
  }
  // COCO-18 by name from the truth's joints; ears either side of the head, the face ahead of it.
  const int coco[18] = {15, 12, 17, 19, 21, 16, 18, 20, 2, 5, 8, 1, 4, 7, 15, 15, 15, 15};
  npy::Array kp{{frames, 3, 18}, std::vector<double>(size_t(frames) * 54, 0.0)}, valid{{frames}, std::vector<double>(size_t(frames), 1.0)};
  for (int k = 0; k < frames; ++k) {
    const Eigen::Vector3d* J = &G[size_t(k) * 24];
    const Eigen::Vector3d side = 0.07 * (J[16] - J[17]).normalized();
    for (int i = 0; i < 18; ++i) {
      Eigen::Vector3d X = J[coco[i]];
      if (i == 16) X -= side;  // REar
      if (i == 17) X += side;  // LEar
      if (i == 0 || i == 14 || i == 15) X += Eigen::Vector3d(0, 0, 0.05);
      const Eigen::Vector2d uv = cams[size_t(k)].project(X);
      const bool undetected = p == 0 && (k == 70 || k == 71);
      kp.data[size_t(k) * 54 + size_t(i)] = undetected ? 0 : uv.x();
      kp.data[size_t(k) * 54 + 18 + size_t(i)] = undetected ? 0 : uv.y();
      kp.data[size_t(k) * 54 + 36 + size_t(i)] = undetected ? 0 : 0.9;
    }
    if (p == 0 && k >= 50 && k <= 52) valid.data[size_t(k)] = 0;
  }
  const std::string n = std::to_string(p);
  raw["poses_" + n] = npy::format(poses, true);
  raw["trans_" + n] = npy::format(trans, true);
  raw["betas_" + n] = npy::format(npy::Array{{long(betas.size())}, betas}, true);
  raw["poses2d_" + n] = npy::format(kp, true);
  raw["campose_valid_" + n] = npy::format(valid, true);
  raw["gender_" + n] = npy::format(npy::Array{{}, {double(gender)}}, true);
}

inline npz::Members camera_members(const std::vector<Camera>& cams, int persons) {
  npy::Array poses{{long(cams.size()), 4, 4}, {}}, K{{3, 3}, {cams[0].fx, 0, cams[0].cx, 0, cams[0].fy, cams[0].cy, 0, 0, 1}};
  for (const Camera& c : cams)
    for (int r = 0; r < 4; ++r)
      for (int col = 0; col < 4; ++col) poses.data.push_back(r < 3 ? (col < 3 ? c.R(r, col) : c.t[r]) : (col == 3 ? 1.0 : 0.0));
  return {{"cam_poses", npy::format(poses, true)},
          {"cam_intrinsics", npy::format(K, true)},
          {"persons", npy::format(npy::Array{{}, {double(persons)}}, true)}};
}

// Under dir: 3dpw/sequenceFiles/test/{downtown_walking_00, office_phoneCall_00}.pkl (one and two
// people, 120 frames), raw/ (what they were written from) and body.npz (a synthetic SMPL).
inline ThreedpwTree write_threedpw_tree(const std::filesystem::path& dir, const Motion& a, const Motion& b) {
  namespace fs = std::filesystem;
  ThreedpwTree t{dir / "3dpw", dir / "body.npz", dir / "raw"};
  fs::create_directories(t.raw);
  io::write_file_atomic(t.body.string(), npz::format(synthetic_smpl_members(24, 6, 10), true));
  const SmplModel body = read_smpl_model(t.body.string());
  const std::vector<double> b1 = {0.5, -0.3, 0.2, 0, 0, 0, 0, 0, 0, 0}, b2 = {-0.4, 0.6, 0, 0.1, 0, 0, 0, 0, 0, 0};
  std::vector<Camera> cams;
  npz::Members one;
  threedpw_person(one, 0, a, 120, body, b1, 1, nullptr, cams);
  one.merge(camera_members(cams, 1));
  io::write_file_atomic((t.raw / "downtown_walking_00.npz").string(), npz::format(one, true));
  npz::Members two;
  threedpw_person(two, 0, b, 120, body, b2, 2, nullptr, cams);
  std::vector<Camera> same;
  threedpw_person(two, 1, a, 120, body, b1, 1, &cams, same);
  two.merge(camera_members(cams, 2));
  io::write_file_atomic((t.raw / "office_phoneCall_00.npz").string(), npz::format(two, true));
  const std::string cmd = "/usr/bin/python3 '" + std::string(NRMF_SOURCE_DIR) + "/tests/scripts/write_3dpw_pickles.py' '" + t.raw.string() +
                          "' '" + (t.root / "sequenceFiles" / "test").string() + "'";
  if (std::system(cmd.c_str()) != 0) throw std::runtime_error("write_3dpw_pickles.py failed (needs python3-numpy)");
  return t;
}

}  // namespace nrmf::test
