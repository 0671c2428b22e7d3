// Body height chains and the scale to the training subjects' (body_scale.hpp).
#include "host/tto/body_scale.hpp"

#include <algorithm>
#include <map>
#include <mutex>

namespace nrmf::tto {

double height_chain(const std::vector<double>& b) {
  if (b.size() < size_t(kCanonicalJoints)) return 0;
  return b[3] + b[6] + b[9] + b[12] + b[15] + 0.5 * (b[4] + b[5] + b[7] + b[8]);
}

double training_height_chain(const Model& model) {
  const MotionLibrary* library = model.motion_library.get();
  if (!library || library->empty()) return 0;
  static std::mutex mutex;
  static std::map<const MotionLibrary*, double> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  if (auto it = cache.find(library); it != cache.end()) return it->second;
  const Skeleton& s = model.skeleton;
  std::vector<std::vector<double>> lengths(static_cast<size_t>(kCanonicalJoints));
  std::vector<Eigen::Vector3d> frame(kCanonicalJoints);
  for (int c = 0; c < library->clips(); ++c)
    for (int t = 0; t < library->frames(c); t += 10) {
      library->decode(c, t, 1, frame.data());
      for (int j = 1; j < kCanonicalJoints; ++j) lengths[size_t(j)].push_back((frame[size_t(j)] - frame[size_t(s.parents[j])]).norm());
    }
  std::vector<double> bones(size_t(kCanonicalJoints), 0.0);
  for (int j = 1; j < kCanonicalJoints; ++j) {
    std::vector<double>& v = lengths[size_t(j)];
    if (v.empty()) continue;
    std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
    bones[size_t(j)] = v[v.size() / 2];
  }
  return cache[library] = height_chain(bones);
}

double body_scale(const Model& model, const std::vector<double>& bones) {
  const double ref = training_height_chain(model), own = height_chain(bones);
  if (!(ref > 0) || !(own > 0)) return 1;
  return std::clamp(ref / own, 0.5, 2.0);
}

}  // namespace nrmf::tto
