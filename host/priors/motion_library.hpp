// The motion library (in-betweening by motion matching; host/tto/library_fill): clips
// of joint positions, their candidate windows per gap shape in whitened principal components, and
// the model file's optional /motion_library group, the training trials' clips (docs/model-format.md).
#pragma once

#include <Eigen/Core>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "host/dataset/dataset.hpp"
#include "host/io/hdf5_file.hpp"

namespace nrmf {

using MotionClips = std::vector<std::vector<Eigen::Vector3d>>;  // each T x 22 joint positions, at 30 fps

// The candidate windows of one shape (context frames, gap length) of a library: their known frames
// whitened by the principal components of the windows (kLibraryComponents), the search space.
struct LibraryWindows {
  std::vector<std::pair<int, int>> at;  // (clip, start) per window
  Eigen::VectorXf mean;                 // of the known frames' coordinates
  Eigen::MatrixXf whiten;               // coordinates -> whitened components
  Eigen::MatrixXf features;             // components x windows
};
constexpr int kLibraryComponents = 60;
constexpr int kLibraryStride = 3;  // candidate windows start every 3 frames

// A window's canonical frame, taken from one of its frames (22 joints): x -> R (x - centre), the
// pelvis at the origin and the hips turned to +x about +y.
struct LibraryFrame {
  Eigen::Vector3d centre;
  Eigen::Matrix3d R;
};
LibraryFrame library_frame(const Eigen::Vector3d* frame);

// The search compares every third context frame back from the last (frames C-1, C-4, ...) and
// the frame after the gap. On the in-betweening validation windows (10 context frames) every
// frame, every 2nd, 3rd, 5th and 9th gave L2P 0.1864, 0.1872, 0.1846, 0.1921, 0.1866 at gap 30
// and, with only other datasets' trials in the library, 0.2698, 0.2728, 0.2637, 0.2639, 0.2842
// (0.3566, 0.3488, 0.3433, 0.3531, 0.3490 at gap 45); every 3rd also costs a fifth of every
// frame's search.
constexpr int kLibraryContextStep = 3;
int library_known_frames(int C);  // the frames library_known_coordinates compares
// The known frames of the L-frame window starting at q, in the canonical frame of its frame C-1:
// library_known_frames(C) x 22 x 3 coordinates into out.
void library_known_coordinates(const Eigen::Vector3d* q, int C, int L, float* out);

// The joint-position clips, kept as they are stored: 1-mm steps of int16 about each clip's centre
// (a clip more than 32 m across is cut into pieces that are not), 21 bytes per joint second.
class MotionLibrary {
 public:
  explicit MotionLibrary(const MotionClips& clips = {}, int stride = kLibraryStride);
  // The /motion_library group of a model file, read on first use (its errors name the file then).
  static std::shared_ptr<const MotionLibrary> in_model_file(const std::string& path);

  int clips() const;
  int frames(int clip) const;
  long total_frames() const;  // over all clips
  // Frames [frame, frame + count) of a clip, 22 joints each, into out.
  void decode(int clip, int frame, int count, Eigen::Vector3d* out) const;
  int stride() const { return stride_; }
  bool empty() const { return clips() == 0; }
  // The windows of a shape, built on first use and kept.
  const LibraryWindows& windows(int context, int gap) const;
  // Writes /motion_library (docs/model-format.md).
  void write(h5::File& h) const;

 private:
  struct Store {
    std::vector<int16_t> q;     // frames x 22 x 3, all clips after one another
    std::vector<size_t> first;  // per clip, its first frame in q; one more at the end
    std::vector<Eigen::Vector3d> centre;
    double unit = 1e-3;
  };
  const Store& store() const;
  static void decode(const Store& st, int clip, int frame, int count, Eigen::Vector3d* out);
  static Store read(const h5::File& h, const std::string& what);

  mutable std::mutex mutex_;
  mutable Store store_;
  mutable std::string file_;  // where the clips are still to be read from; empty once read
  int stride_;
  mutable std::map<std::pair<int, int>, std::unique_ptr<LibraryWindows>> shapes_;
};

// The joints of the training trials (the validation ones too when `with_validation`, as
// --oracle-coverage): the library `nrmf train` writes. *frames, when set, gets their frame count.
MotionClips training_clips(const std::vector<Trial>& trials, bool with_validation, long* frames = nullptr);

}  // namespace nrmf
