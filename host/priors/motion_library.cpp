// The motion library's windows (whitened once per shape) and its model-file group
// (motion_library.hpp, docs/model-format.md).
#include "host/priors/motion_library.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "kernels/error.hpp"
#include "kernels/priors/window_prior.hpp"

namespace nrmf {

using Eigen::Vector3d;

namespace {

constexpr int J = 22;
// Windows the covariance is estimated from. With them and leading_eigenpairs (and the positions
// kept to the millimetre), in-betweening's L2P at gap 30 was 0.1864 with the training set and
// 0.2698 with other datasets' trials, against 0.1874 and 0.2706 from every fourth window (13,000)
// and a full eigensolver (both measured comparing every context frame).
constexpr int kCovarianceWindows = 2048;

// The d leading eigenpairs of a symmetric positive semi-definite matrix, descending: subspace
// iteration on d + 20 vectors (from a fixed pseudo-random start), then Rayleigh-Ritz. The library's
// whitening needs only its leading subspace, where a full eigensolver of the covariance (726 x 726
// when every context frame was compared) took most of an in-betweening command's time.
void leading_eigenpairs(const Eigen::MatrixXd& A, int d, Eigen::VectorXd* values, Eigen::MatrixXd* vectors) {
  const int D = int(A.rows()), p = std::min(D, d + 20);
  Eigen::MatrixXd Q(D, p);
  if (p == D) {
    Q.setIdentity();
  } else {
    uint64_t state = 0x9e3779b97f4a7c15ull;
    for (int j = 0; j < p; ++j)
      for (int i = 0; i < D; ++i) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        Q(i, j) = double(state >> 11) / double(1ull << 53) - 0.5;
      }
    for (int it = 0; it < 12; ++it) {
      const Eigen::MatrixXd Y = A * Q;
      Q = Eigen::HouseholderQR<Eigen::MatrixXd>(Y).householderQ() * Eigen::MatrixXd::Identity(D, p);
    }
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Q.transpose() * A * Q);
  values->resize(d);
  vectors->resize(D, d);
  for (int r = 0; r < d; ++r) {
    (*values)[r] = eig.eigenvalues()[p - 1 - r];  // eigenvalues ascend
    vectors->col(r) = Q * eig.eigenvectors().col(p - 1 - r);
  }
}

}  // namespace

LibraryFrame library_frame(const Vector3d* frame) { return {frame[0], heading_turn(frame[1] - frame[2])}; }

int library_known_frames(int C) { return (C - 1) / kLibraryContextStep + 2; }

void library_known_coordinates(const Vector3d* q, int C, int L, float* out) {
  const LibraryFrame f = library_frame(q + size_t(C - 1) * J);
  size_t k = 0;
  auto put = [&](const Vector3d* frame) {
    for (int i = 0; i < J; ++i) {
      const Vector3d v = f.R * (frame[i] - f.centre);
      for (int a = 0; a < 3; ++a) out[k++] = float(v[a]);
    }
  };
  for (int m = C - 1; m >= 0; m -= kLibraryContextStep) put(q + size_t(m) * J);
  put(q + size_t(L - 1) * J);
}

MotionLibrary::MotionLibrary(const MotionClips& clips, int stride) : stride_(std::max(1, stride)) {
  Store& st = store_;
  st.first.push_back(0);
  for (size_t c = 0; c < clips.size(); ++c) {
    const auto& p = clips[c];
    if (p.size() % J) throw Error("motion library: clip " + std::to_string(c) + " is not whole 22-joint frames");
    for (const Vector3d& x : p)
      if (!x.allFinite()) throw Error("motion library: clip " + std::to_string(c) + " holds a non-finite position");
    // Pieces whose joints stay within the int16 range about their bounding box's centre.
    const size_t T = p.size() / J;
    for (size_t t0 = 0; t0 < T;) {
      Eigen::AlignedBox3d box;
      size_t t1 = t0;
      for (; t1 < T; ++t1) {
        Eigen::AlignedBox3d grown = box;
        for (int i = 0; i < J; ++i) grown.extend(p[t1 * J + size_t(i)]);
        if ((grown.sizes() / st.unit).maxCoeff() > 2.0 * (INT16_MAX - 1)) break;
        box = grown;
      }
      if (t1 == t0) throw Error("motion library: clip " + std::to_string(c) + " spreads one frame's joints over 65 m");
      const Vector3d centre = ((box.min() + box.max()) / (2 * st.unit)).array().round() * st.unit;
      for (size_t t = t0; t < t1; ++t)
        for (int i = 0; i < J; ++i)
          for (int a = 0; a < 3; ++a) st.q.push_back(int16_t(std::lround((p[t * J + size_t(i)][a] - centre[a]) / st.unit)));
      st.centre.push_back(centre);
      st.first.push_back(st.first.back() + (t1 - t0));
      t0 = t1;
    }
  }
}

std::shared_ptr<const MotionLibrary> MotionLibrary::in_model_file(const std::string& path) {
  auto library = std::make_shared<MotionLibrary>();
  library->file_ = path;
  return library;
}

const MotionLibrary::Store& MotionLibrary::store() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (!file_.empty()) {
    store_ = read(h5::File::open(file_), file_);
    file_.clear();
  }
  return store_;
}

int MotionLibrary::clips() const { return int(store().centre.size()); }
int MotionLibrary::frames(int clip) const { return int(store().first[size_t(clip) + 1] - store().first[size_t(clip)]); }
long MotionLibrary::total_frames() const { return long(store().first.back()); }

void MotionLibrary::decode(int clip, int frame, int count, Vector3d* out) const { decode(store(), clip, frame, count, out); }

void MotionLibrary::decode(const Store& st, int clip, int frame, int count, Vector3d* out) {
  const Vector3d& c = st.centre[size_t(clip)];
  const int16_t* q = &st.q[(st.first[size_t(clip)] + size_t(frame)) * J * 3];
  for (int k = 0; k < count * J; ++k, q += 3) out[k] = c + st.unit * Vector3d(q[0], q[1], q[2]);
}

const LibraryWindows& MotionLibrary::windows(int C, int G) const {
  const Store& st = store();
  const int n_clips = int(st.centre.size());
  const std::lock_guard<std::mutex> lock(mutex_);
  std::unique_ptr<LibraryWindows>& slot = shapes_[{C, G}];
  if (slot) return *slot;
  slot = std::make_unique<LibraryWindows>();
  LibraryWindows& w = *slot;
  const int L = C + G + 1, D = library_known_frames(C) * J * 3;
  for (int c = 0; c < n_clips; ++c)
    for (int s = 0; s + L <= int(st.first[size_t(c) + 1] - st.first[size_t(c)]); s += stride_) w.at.emplace_back(c, s);
  const int n = int(w.at.size());
  if (n == 0) return w;
  // Window i's known frames: its context frames and frame L - 1, the gap left out (never read).
  auto known = [&](int i, std::vector<Vector3d>& buffer, float* out) {
    const auto [clip, start] = w.at[size_t(i)];
    for (int f = C - 1; f >= 0; f -= kLibraryContextStep) decode(st, clip, start + f, 1, &buffer[size_t(f) * J]);
    decode(st, clip, start + L - 1, 1, &buffer[size_t(L - 1) * J]);
    library_known_coordinates(buffer.data(), C, L, out);
  };
  // Principal components of about kCovarianceWindows windows spread evenly over the library.
  const int m = std::min(n, kCovarianceWindows);
  Eigen::MatrixXf S(D, m);
#pragma omp parallel
  {
    std::vector<Vector3d> buffer(size_t(L) * J);
#pragma omp for schedule(static)
    for (int j = 0; j < m; ++j) known(int(int64_t(j) * n / m), buffer, S.col(j).data());
  }
  w.mean = S.rowwise().mean();
  S.colwise() -= w.mean;
  const Eigen::MatrixXd cov = (S * S.transpose()).cast<double>() / double(m);
  const int d = std::min(kLibraryComponents, D);
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;
  leading_eigenpairs(cov, d, &values, &vectors);
  // No direction is trusted below the positions' resolution: a small library's covariance has
  // directions of no variance, where the 1-mm rounding alone would decide the nearest window.
  const double floor = std::max(1e-9 * values.maxCoeff(), st.unit * st.unit);
  w.whiten.resize(d, D);
  for (int r = 0; r < d; ++r) w.whiten.row(r) = (vectors.col(r) / std::sqrt(std::max(values[r], floor))).transpose().cast<float>();
  // Whitened features in blocks of windows: one matrix product per block.
  w.features.resize(d, n);
  constexpr int kBlock = 512;
#pragma omp parallel
  {
    Eigen::MatrixXf X(D, kBlock);
    std::vector<Vector3d> buffer(size_t(L) * J);
#pragma omp for schedule(static)
    for (int b = 0; b < (n + kBlock - 1) / kBlock; ++b) {
      const int first = b * kBlock, count = std::min(kBlock, n - first);
      for (int i = 0; i < count; ++i) known(first + i, buffer, X.col(i).data());
      X.leftCols(count).colwise() -= w.mean;
      w.features.middleCols(first, count).noalias() = w.whiten * X.leftCols(count);
    }
  }
  return w;
}

MotionClips training_clips(const std::vector<Trial>& trials, bool with_validation, long* frames) {
  MotionClips clips;
  long n = 0;
  for (const Trial& t : trials)
    if (!t.held_out() || with_validation) {
      clips.push_back(t.imported.motion.joint_positions());
      n += t.imported.motion.frames;
    }
  if (frames) *frames = n;
  return clips;
}

void MotionLibrary::write(h5::File& h) const {
  const Store& st = store();
  if (st.centre.empty()) throw Error("motion library: no clips");
  std::vector<int64_t> frames;
  std::vector<double> centre;
  for (size_t c = 0; c < st.centre.size(); ++c) {
    frames.push_back(int64_t(st.first[c + 1] - st.first[c]));
    centre.insert(centre.end(), {st.centre[c].x(), st.centre[c].y(), st.centre[c].z()});
  }
  h.create_group("/motion_library");
  h.write("/motion_library/frames", frames, {long(frames.size())});
  h.write("/motion_library/centre", centre, {long(frames.size()), 3});
  h.write_compressed("/motion_library/positions", st.q, {long(st.first.back()), J, 3});
  h.set_attr("/motion_library", "unit", st.unit);
}

MotionLibrary::Store MotionLibrary::read(const h5::File& h, const std::string& what) {
  std::vector<long> fs, cs, ps;
  Store st;
  const auto frames = h.read_ints("/motion_library/frames", &fs);
  const auto centre = h.read_doubles("/motion_library/centre", &cs);
  st.q = h.read_shorts("/motion_library/positions", &ps);
  st.unit = h.attr_double("/motion_library", "unit");
  const std::string bad = what + ": /motion_library: ";
  if (fs.size() != 1 || fs[0] < 1 || cs != std::vector<long>{fs[0], 3})
    throw Error(bad + "frames and centre do not describe the same clips");
  if (ps.size() != 3 || ps[1] != J || ps[2] != 3) throw Error(bad + "positions must be (frames, 22, 3)");
  if (!(st.unit > 0) || !std::isfinite(st.unit) || st.unit > 1) throw Error(bad + "unit must be a positive number of metres up to 1");
  st.first.push_back(0);
  for (size_t c = 0; c < frames.size(); ++c) {
    if (frames[c] < 1 || frames[c] > ps[0]) throw Error(bad + "a clip's frame count is out of range");
    st.first.push_back(st.first.back() + size_t(frames[c]));
    const Vector3d x(centre[3 * c], centre[3 * c + 1], centre[3 * c + 2]);
    if (!x.allFinite()) throw Error(bad + "a clip centre is not finite");
    st.centre.push_back(x);
  }
  if (st.first.back() != size_t(ps[0])) throw Error(bad + "the clips' frames do not add up to the positions' rows");
  return st;
}

}  // namespace nrmf
