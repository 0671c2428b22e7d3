// A tiny AMASS tree in the real layouts, written from a motion (docs/benchmarks.md "Fixtures"):
// the SMPL+H release at 120 fps, HuMoR's processed layout, a HumanEva clip HuMoR excludes, a CMU
// clip outside the test split, a shape file that is not motion, and a synthetic body model beside.
#pragma once

#include <filesystem>
#include <string>

#include "host/import/amass.hpp"
#include "host/import/resample.hpp"
#include "host/import/retarget.hpp"
#include "kernels/skeleton/forward_kinematics.hpp"
#include "host/io/npy.hpp"
#include "host/io/npz.hpp"
#include "host/io/text_file.hpp"
#include "kernels/so3/so3.hpp"
#include "smpl_fixture.hpp"

namespace nrmf::test {

// An imported motion's offsets point where its subject's bones point, not along the T-pose's:
// its rotations on a body with SMPL's rest would bend it. The same motion re-expressed on the
// canonical rest directions (bone lengths kept): each joint's global rotation turned by the
// rotation that best takes its children's canonical directions onto the motion's own (Kabsch;
// the minimal rotation for one child), so the joints land where they were (to the fit).
inline Motion on_canonical_rest(const Motion& m) {
  const Skeleton& c = canonical_body();
  const auto children = c.children();
  const std::vector<Eigen::Vector3d>& dirs = canonical_rest_directions();
  std::vector<Eigen::Matrix3d> A(kCanonicalJoints, Eigen::Matrix3d::Identity());
  for (int j = 0; j < kCanonicalJoints; ++j) {
    const auto& kids = children[size_t(j)];
    if (kids.empty()) continue;
    std::vector<Eigen::Vector3d> from, to;
    for (int k : kids) from.push_back(dirs[size_t(k)]), to.push_back(m.skeleton.offsets[size_t(k)].normalized());
    if (kids.size() == 1)
      A[size_t(j)] = Eigen::Quaterniond::FromTwoVectors(from[0], to[0]).toRotationMatrix();
    else
      A[size_t(j)] = kabsch(from, to, std::vector<double>(from.size(), 1.0));
  }
  std::vector<Eigen::Vector3d> P(m.local.size());
  std::vector<Quatd> G(m.local.size());
  forward_kinematics(m.skeleton, m.frames, m.root.data(), m.local.data(), P.data(), G.data());
  Motion out = m;
  std::vector<double> lengths = m.skeleton.bone_lengths();
  out.skeleton = c.with_bone_lengths(lengths);
  for (int t = 0; t < m.frames; ++t)
    for (int j = 0; j < kCanonicalJoints; ++j) {
      auto g = [&](int i) {
        return so3::quat_from_matrix(Eigen::Matrix3d(so3::matrix_from_quat(G[size_t(t) * kCanonicalJoints + i]) * A[size_t(i)]));
      };
      const int p = c.parents[size_t(j)];
      out.rotation(t, j) = so3::canonical_hemisphere(p < 0 ? g(j) : g(p).conjugate() * g(j));
    }
  return out;
}

// The motion's poses (T, 22 + hands) as axis-angles with AMASS's Z-up root, and trans, at `fps`
// (SLERP from the motion's 30).
inline npz::Members amass_release_members(const Motion& m, double fps, int pose_joints, const std::vector<double>& betas) {
  std::vector<double> times(size_t(m.frames));
  for (int t = 0; t < m.frames; ++t) times[size_t(t)] = t / m.fps;
  const Resampled r = resample(times, m.root, m.local, m.joints(), fps);
  Motion at = m;
  at.frames = int(r.times.size()), at.root = r.root, at.local = r.local, at.fps = fps;
  const npz::Members base = amass_members(at, "neutral", betas);
  const npy::Array body = npy::parse(base.at("poses"), "poses"), trans = npy::parse(base.at("trans"), "trans");
  npy::Array poses{{at.frames, 3L * pose_joints}, std::vector<double>(size_t(at.frames) * 3 * size_t(pose_joints), 0.0)};
  for (int t = 0; t < at.frames; ++t)
    for (int k = 0; k < 66; ++k) poses.data[size_t(t) * 3 * size_t(pose_joints) + size_t(k)] = body.data[size_t(t) * 66 + size_t(k)];
  return {{"poses", npy::format(poses, true)},
          {"trans", npy::format(trans, true)},
          {"betas", npy::format(npy::Array{{long(betas.size())}, betas}, true)},
          {"gender", npy::format_text("neutral")},
          {"mocap_framerate", npy::format(npy::Array{{}, {fps}}, true)}};
}

// HuMoR's processed file: root_orient, pose_body, trans, betas and an integer fps of 30.
inline npz::Members humor_members(const Motion& m, const std::vector<double>& betas) {
  const npz::Members base = amass_members(m, "neutral", betas);
  std::string fps = npy::format(npy::Array{{}, {30.0}}, true);
  // np.savez(fps=30) stores '<i8'.
  {
    std::string h = "{'descr': '<i8', 'fortran_order': False, 'shape': (), }";
    h.resize(((h.size() + 11) / 64 + 1) * 64 - 11, ' ');
    h += '\n';
    fps = std::string("\x93NUMPY\x01\0", 8) + char(h.size() & 0xff) + char(h.size() >> 8) + h;
    const int64_t v = 30;
    fps.append(reinterpret_cast<const char*>(&v), 8);
  }
  return {{"root_orient", base.at("root_orient")},
          {"pose_body", base.at("pose_body")},
          {"trans", base.at("trans")},
          {"betas", npy::format(npy::Array{{long(betas.size())}, betas}, true)},
          {"fps", fps}};
}

struct AmassTree {
  std::filesystem::path root, body;
};

// Under dir: amass/ (the tree) and body.npz (a synthetic SMPL+H-sized tree of 52 joints is not
// needed: 24 joints, SMPL's layout).
inline AmassTree write_amass_tree(const std::filesystem::path& dir, const Motion& walk, const Motion& other) {
  namespace fs = std::filesystem;
  AmassTree t{dir / "amass", dir / "body.npz"};
  const std::vector<double> betas = {0.8, -0.5, 0.3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  auto put = [&](const fs::path& rel, const npz::Members& m, bool compress) {
    fs::create_directories((t.root / rel).parent_path());
    io::write_file_atomic((t.root / rel).string(), npz::format(m, compress));
  };
  const Motion a = on_canonical_rest(walk), b = on_canonical_rest(other);
  put("Transitions_mocap/mazen_c3d/walk_turn_poses.npz", amass_release_members(a, 120, 52, betas), false);
  put("SSM_synced/20160330_03333/punch_kick_poses_" + std::to_string(other.frames) + "_frames_30_fps.npz", humor_members(b, betas), true);
  put("HumanEva/S1/Box_1_poses.npz", amass_release_members(b, 60, 52, betas), false);
  put("HumanEva/S2/Walking_1_poses.npz", amass_release_members(a, 60, 52, betas), false);
  put("CMU/07/07_01_poses.npz", amass_release_members(a, 120, 52, betas), false);
  put("Transitions_mocap/mazen_c3d/shape.npz", {{"betas", npy::format(npy::Array{{16}, betas}, true)}}, false);
  io::write_file_atomic(t.body.string(), npz::format(synthetic_smpl_members(24, 6, 16), true));
  return t;
}

}  // namespace nrmf::test
