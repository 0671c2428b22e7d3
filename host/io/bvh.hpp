// BVH files as they are written (any depth, channel order, end sites, position channels on any
// joint), the evaluation of a frame to local rotations/translations, and the writer (DESIGN §3).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf::bvh {

enum class Channel { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };
const char* channel_name(Channel c);

struct Joint {
  std::string name;  // "End Site" joints get "<parent>_end"
  int parent = -1;   // index into File::joints, -1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<Channel> channels;
  bool end_site = false;
};

struct File {
  std::vector<Joint> joints;  // in file (depth-first) order, end sites included
  double frame_time = 1.0 / 30.0;
  int frames = 0;
  std::vector<double> values;  // frames x channel_count(), as written (degrees, file units)

  int channel_count() const;
  std::vector<int> first_channel() const;  // per joint, index of its first channel
  int index_of(const std::string& name) const;
  double fps() const { return 1.0 / frame_time; }
};

// Errors name the file (`source`) and the line.
File parse(const std::string& text, const std::string& source);
File read(const std::string& path);
std::string format(const File& f);
void write(const File& f, const std::string& path);  // atomic

// Local rotation and translation of every joint at `frame`. Rotation channels compose left to
// right in their listed order; position channels replace the matching offset component.
void evaluate(const File& f, int frame, Quatd* rotation, Eigen::Vector3d* translation);

// The skeleton of the file's joints (end sites dropped when asked), offsets scaled by `scale`.
Skeleton skeleton(const File& f, double scale, bool with_end_sites);

// A BVH of a skeleton's motion: root with XYZ position + ZYX rotation channels, every other joint
// ZYX rotation channels, leaves closed by zero end sites. local: frames*J, root: frames.
File from_motion(const Skeleton& skel, double fps, int frames, const Eigen::Vector3d* root, const Quatd* local);

}  // namespace nrmf::bvh
