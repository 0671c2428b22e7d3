// Body height chains and the scale to the training subjects' (body_scale.hpp).
#include "host/tto/body_scale.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

namespace nrmf::tto {

double height_chain(const std::vector<double>& b) {
  if (b.size() < size_t(kCanonicalJoints)) return 0;
  return b[3] + b[6] + b[9] + b[12] + b[15] + 0.5 * (b[4] + b[5] + b[7] + b[8]);
}

namespace {

// Per bone, the median length over every 10th frame of the given library clips.
std::vector<double> median_bones(const MotionLibrary& library, int first, int last, const std::vector<int>& parents) {
  std::vector<std::vector<double>> lengths(static_cast<size_t>(kCanonicalJoints));
  std::vector<Eigen::Vector3d> frame(kCanonicalJoints);
  for (int c = first; c < last; ++c)
    for (int t = 0; t < library.frames(c); t += 10) {
      library.decode(c, t, 1, frame.data());
      for (int j = 1; j < kCanonicalJoints; ++j)
        lengths[size_t(j)].push_back((frame[size_t(j)] - frame[size_t(parents[size_t(j)])]).norm());
    }
  std::vector<double> bones(size_t(kCanonicalJoints), 0.0);
  for (int j = 1; j < kCanonicalJoints; ++j) {
    std::vector<double>& v = lengths[size_t(j)];
    if (v.empty()) continue;
    std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
    bones[size_t(j)] = v[v.size() / 2];
  }
  return bones;
}

// Once per library: the pooled median bones and each clip's own.
struct TrainingBodies {
  std::vector<double> pooled;
  std::vector<std::vector<double>> per_clip;
};
const TrainingBodies& training_bodies(const Model& model) {
  static const TrainingBodies none;
  const MotionLibrary* library = model.motion_library.get();
  if (!library || library->empty()) return none;
  static std::mutex mutex;
  static std::map<const MotionLibrary*, TrainingBodies> cache;
  const std::lock_guard<std::mutex> lock(mutex);
  if (auto it = cache.find(library); it != cache.end()) return it->second;
  TrainingBodies b;
  b.pooled = median_bones(*library, 0, library->clips(), model.skeleton.parents);
  for (int c = 0; c < library->clips(); ++c) {
    std::vector<double> bones = median_bones(*library, c, c + 1, model.skeleton.parents);
    if (height_chain(bones) > 0) b.per_clip.push_back(std::move(bones));
  }
  return cache[library] = std::move(b);
}

}  // namespace

const std::vector<double>& training_bones(const Model& model) { return training_bodies(model).pooled; }

double training_height_chain(const Model& model) { return height_chain(training_bones(model)); }

double body_scale(const Model& model, const std::vector<double>& bones) {
  const double ref = training_height_chain(model), own = height_chain(bones);
  if (!(ref > 0) || !(own > 0)) return 1;
  return std::clamp(ref / own, 0.5, 2.0);
}

std::vector<double> prior_bones(const Model& model, const std::vector<double>& own) {
  const double size = height_chain(own);
  if (!(size > 0)) return {};
  // The training body nearest in proportions (bones over height chain), scaled to this one by the
  // legs: the spine and neck are where the conventions differ (on the SMPL-body fixtures the leg
  // scale gave 26.99 and 24.11 mm against 27.30 and 24.74 by the height chain).
  const std::vector<double>* best = nullptr;
  double best_d = 1e300;
  for (const std::vector<double>& b : training_bodies(model).per_clip) {
    const double h = height_chain(b);
    double d = 0;
    for (int j = 1; j < kCanonicalJoints; ++j) d += std::pow(b[size_t(j)] / h - own[size_t(j)] / size, 2);
    if (d < best_d) best_d = d, best = &b;
  }
  // A body whose proportions some training subject shares keeps its own bones: on the disjoint
  // split's CMU and Bandai clips the nearest training body lies 0.006-0.063 away (tuning and test
  // parts, 168 windows each) and taking it cost 0.10 mm on the tuning part; SMPL-family bodies lie
  // 0.09-0.16 away (docs/method.md "The training body").
  if (!best || std::sqrt(best_d) <= kOwnBodyWithin) return {};
  std::vector<double> out(best->size());
  auto leg = [](const std::vector<double>& b) { return 0.5 * (b[4] + b[5] + b[7] + b[8]); };
  const double k = leg(*best) > 0 && leg(own) > 0 ? leg(own) / leg(*best) : size / height_chain(*best);
  for (size_t j = 0; j < out.size(); ++j) out[j] = (*best)[j] * k;
  return out;
}

}  // namespace nrmf::tto
