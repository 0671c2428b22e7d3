// LaFAN1's in-betweening protocol as its official benchmark computes it (docs/benchmarks.md
// "LaFAN1"): files `THEME_subjectN.bvh`, local quaternions with sign continuity, windows centred on
// the root's mean XZ and turned to face +X at the last context frame, the training actors' position
// statistics, the zero-velocity and interpolation baselines, and L2Q, L2P and NPSS.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "host/io/bvh.hpp"
#include "kernels/so3/so3.hpp"

namespace nrmf::benchmark {

struct Lafan1File {
  std::string path, name, subject;  // name: the file's stem ("walk1_subject5"), subject: "subject5"
};
// Every `SEQ_SUBJECT.bvh` under dir (any depth), sorted by name. Throws nrmf::Error when dir is not
// a folder or holds none.
std::vector<Lafan1File> find_lafan1_files(const std::string& dir);

// A file as the official reader keeps it: the joints without end sites, their parents and offsets
// (file units), the root's position per frame and every joint's local quaternion per frame, each
// joint's sign kept continuous over time.
struct Lafan1Anim {
  std::vector<std::string> names;
  std::vector<int> parents;
  std::vector<Eigen::Vector3d> offsets;
  std::vector<int> file_joint;  // index of each joint in bvh::File::joints
  int frames = 0;
  std::vector<Eigen::Vector3d> root;  // frames
  std::vector<Quatd> local;           // frames x joints
  int joints() const { return int(names.size()); }
};
Lafan1Anim lafan1_anim(const bvh::File& f);
// Flips each quaternion of a (frames x joints) array whose dot with the previous frame's is negative.
void keep_sign_continuity(std::vector<Quatd>& local, int frames, int joints);

// The protocol's turn of a window: the root's mean XZ over the window removed, then a rotation
// about Y (the inverse of `facing`) so the root's +Y axis at the last context frame points at +X.
struct WindowFrame {
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();  // subtracted from the root (Y component zero)
  Quatd facing;                                     // the window's turn is facing^-1
  Eigen::Vector3d root(const Eigen::Vector3d& p) const;
  Quatd root_rotation(const Quatd& q) const;
};
// A window of frames [start, start + length): its frame (from its own root) and its normalised
// roots and locals.
struct Lafan1Window {
  int start = 0, frames = 0;
  WindowFrame frame;
  std::vector<Eigen::Vector3d> root;
  std::vector<Quatd> local;
};
Lafan1Window lafan1_window(const Lafan1Anim& a, int start, int length, int n_past);
// The official sliding windows: starts 0, offset, 2 offset, ... while start + length < frames.
std::vector<int> window_starts(int frames, int length, int offset);

// Global rotations and positions (frames x joints) of roots and locals on the given offsets.
void lafan1_fk(const std::vector<int>& parents, const std::vector<Eigen::Vector3d>& offsets, int frames, const Eigen::Vector3d* root,
               const Quatd* local, Quatd* global_rotation, Eigen::Vector3d* global_position);

// Mean and (population) standard deviation of every global position coordinate (3 per joint) over
// the training windows' frames, and the offsets the benchmark uses (the first training file's).
struct Lafan1Stats {
  std::vector<double> mean, stddev;
  std::vector<Eigen::Vector3d> offsets;
  std::vector<int> parents;
  size_t windows = 0;
};
class Lafan1StatsBuilder {
 public:
  void add(const Lafan1Anim& a, int window = 50, int offset = 20, int n_past = 10);
  Lafan1Stats finish() const;  // throws nrmf::Error when no window was added

 private:
  std::vector<double> sum_, sum_sq_;
  std::vector<Eigen::Vector3d> offsets_;
  std::vector<int> parents_;
  size_t windows_ = 0, samples_ = 0;
};

// The transition of one window and gap: frames n_past .. n_past + gap - 1 predicted, the keyframe
// at n_past + gap. Roots and locals over the gap's frames only.
struct Transition {
  std::vector<Eigen::Vector3d> root;
  std::vector<Quatd> local;
};
Transition zero_velocity(const Lafan1Window& w, int joints, int n_past, int gap);
Transition interpolation(const Lafan1Window& w, int joints, int n_past, int gap);
// The official SLERP: the shorter way, linear weights when the quaternions are within 1 - 0.01.
Quatd lafan1_slerp(const Quatd& a, const Quatd& b, double t);

// Sums over windows of the protocol's three metrics for one gap and method.
struct TransitionScore {
  double l2q_sum = 0, l2p_sum = 0;  // over (window, frame)
  double npss_weighted = 0, npss_weight = 0;
  size_t frames = 0, windows = 0;
  double l2q() const { return frames ? l2q_sum / double(frames) : 0; }
  double l2p() const { return frames ? l2p_sum / double(frames) : 0; }
  double npss() const { return npss_weight > 0 ? npss_weighted / npss_weight : 0; }
};
// Scores a predicted transition against the window's truth: L2Q on global quaternions (no sign
// alignment), L2P on positions normalised by the statistics, NPSS pooled as fast_npss pools it.
// Returns this window's own (l2q, l2p) means.
std::pair<double, double> score_transition(const Transition& pred, const Lafan1Window& truth, const std::vector<int>& parents,
                                           const Lafan1Stats& stats, int n_past, int gap, TransitionScore& into);

}  // namespace nrmf::benchmark
