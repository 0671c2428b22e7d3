// A tiny LaFAN1 folder in the real layout, written from canonical motions (docs/benchmarks.md
// "Fixtures"): LaFAN1's 22 joints in its file order, end sites, centimetres, ZYX channels, a zero
// pose that lays every bone along +X, and files named THEME_subjectN.bvh.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "host/import/rig_out.hpp"
#include "host/import/source_profile.hpp"
#include "host/io/bvh.hpp"
#include "kernels/so3/so3.hpp"

namespace nrmf::test {

// LaFAN1's joints in file order with the canonical joint each one is.
inline const std::vector<std::pair<const char*, int>>& lafan1_joints() {
  static const std::vector<std::pair<const char*, int>> j = {
      {"Hips", 0},           {"LeftUpLeg", 1}, {"LeftLeg", 4},       {"LeftFoot", 7},  {"LeftToe", 10},     {"RightUpLeg", 2},
      {"RightLeg", 5},       {"RightFoot", 8}, {"RightToe", 11},     {"Spine", 3},     {"Spine1", 6},       {"Spine2", 9},
      {"Neck", 12},          {"Head", 15},     {"LeftShoulder", 13}, {"LeftArm", 16},  {"LeftForeArm", 18}, {"LeftHand", 20},
      {"RightShoulder", 14}, {"RightArm", 17}, {"RightForeArm", 19}, {"RightHand", 21}};
  return j;
}

inline Motion motion_frames(const Motion& m, int start, int count) {
  Motion w = m;
  w.frames = count;
  w.root.assign(m.root.begin() + start, m.root.begin() + start + count);
  w.local.assign(m.local.begin() + long(start) * m.joints(), m.local.begin() + long(start + count) * m.joints());
  return w;
}

// The motion on a LaFAN1-layout rig: each joint's frame is the canonical one turned so that its
// first child's bone lies along +X (and twisted about it), as LaFAN1's zero pose lays them.
inline bvh::File lafan1_file_of(const Motion& m) {
  const auto kids = m.skeleton.children();
  std::array<Quatd, kCanonicalJoints> A;
  for (int c = 0; c < kCanonicalJoints; ++c) {
    const Eigen::Quaterniond twist(Eigen::AngleAxisd(0.3 + 0.1 * c, Eigen::Vector3d::UnitX()));
    Eigen::Quaterniond swing = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()));
    if (!kids[size_t(c)].empty())
      swing = Eigen::Quaterniond::FromTwoVectors(m.skeleton.offsets[size_t(kids[size_t(c)][0])], Eigen::Vector3d::UnitX());
    const Eigen::Quaterniond a = twist * swing;
    A[size_t(c)] = {a.w(), a.x(), a.y(), a.z()};
  }
  bvh::File t;
  t.frame_time = 1.0 / 30.0;
  std::vector<int> file_of(kCanonicalJoints, -1);
  for (const auto& [name, c] : lafan1_joints()) {
    const int p = m.skeleton.parents[size_t(c)];
    // A joint follows its parent, or the end site closing the previous chain.
    bvh::Joint j;
    j.name = name;
    j.parent = p < 0 ? -1 : file_of[size_t(p)];
    j.offset = p < 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(100.0 * so3::act(A[size_t(p)], m.skeleton.offsets[size_t(c)]));
    j.channels = p < 0 ? std::vector<bvh::Channel>{bvh::Channel::Xposition, bvh::Channel::Yposition, bvh::Channel::Zposition,
                                                   bvh::Channel::Zrotation, bvh::Channel::Yrotation, bvh::Channel::Xrotation}
                       : std::vector<bvh::Channel>{bvh::Channel::Zrotation, bvh::Channel::Yrotation, bvh::Channel::Xrotation};
    file_of[size_t(c)] = int(t.joints.size());
    t.joints.push_back(j);
    if (kids[size_t(c)].empty()) {
      bvh::Joint e;
      e.name = std::string(name) + "_end";
      e.parent = file_of[size_t(c)];
      e.offset = Eigen::Vector3d(5, 0, 0);
      e.end_site = true;
      t.joints.push_back(e);
    }
  }
  t.frames = 1;
  t.values.assign(size_t(t.channel_count()), 0.0);
  Imported im;
  im.profile = read_joint_map(std::string(NRMF_SOURCE_DIR) + "/maps/lafan1.json");
  im.alignment = A;
  RigOutOptions o;
  o.new_motion = true;
  return onto_source_rig(t, im, m, o).file;
}

// Under dir: one 90-frame file per training actor, two 100-frame files of the test actor (one
// test window each), an actor outside the protocol and a BVH whose name is not LaFAN1's.
inline std::filesystem::path write_lafan1_folder(const std::filesystem::path& dir, const Motion& a, const Motion& b) {
  namespace fs = std::filesystem;
  fs::create_directories(dir / "lafan1");
  auto put = [&](const std::string& name, const Motion& m, int start, int count) {
    bvh::write(lafan1_file_of(motion_frames(m, start, count)), (dir / "lafan1" / (name + ".bvh")).string());
  };
  put("walk1_subject1", a, 0, 90);
  put("walk2_subject2", b, 10, 90);
  put("walk3_subject3", a, 40, 90);
  put("run1_subject4", b, 60, 90);
  put("walk1_subject5", a, 20, 100);
  put("dance2_subject5", b, 30, 100);
  put("walk1_subject6", a, 0, 80);
  put("notes", b, 0, 70);
  return dir / "lafan1";
}

}  // namespace nrmf::test
