// A scene as PROX gives it: a signed distance grid SCENE_sdf.npy (float32, D^3 values,
// flat or (D, D, D), metres, negative inside objects) with SCENE.json ({"min": [x, y, z], "max":
// [x, y, z], "dim": D}), sampled trilinearly as PROX's grid_sample does: sample (i, j, k) lies at
// min + (i, j, k) (max - min) / (D - 1), i along x and k along z, and points outside take the
// border's value. Coordinates are nrmf's world (metres, Y up).
#pragma once

#include <Eigen/Core>
#include <cstdlib>
#include <functional>
#include <new>
#include <string>
#include <vector>

namespace nrmf {

// Grids are large (256^3 floats are 67 MB): their storage asks for transparent huge pages and is
// not zero-filled first, since page faults dominated reading such a grid (0.43 s of 4 KB faults
// for 67 MB on the development machine, against 0.1 s with huge pages).
template <typename T>
struct GridAllocator {
  using value_type = T;
  GridAllocator() = default;
  template <typename U>
  GridAllocator(const GridAllocator<U>&) {}
  T* allocate(size_t n);
  void deallocate(T* p, size_t) { std::free(p); }
  template <typename U>
  void construct(U* p) {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
  bool operator==(const GridAllocator&) const { return true; }
};
using GridValues = std::vector<float, GridAllocator<float>>;

struct SceneSdf {
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Ones();
  int dim = 0;
  GridValues values;  // dim^3, at (i * dim + j) * dim + k

  // The trilinear value at p, and when grad is set its gradient (zero along an axis where p lies
  // outside the grid, as the border padding is constant there).
  double distance(const Eigen::Vector3d& p, Eigen::Vector3d* grad = nullptr) const;
  // Throws nrmf::Error naming `source` when sizes disagree, the box is empty or (with values) a
  // value is not finite.
  void validate(const std::string& source, bool values = true) const;
};

// A grid of an analytic signed distance over [min, max] (synthetic scenes, tests).
SceneSdf sample_sdf(const std::function<double(const Eigen::Vector3d&)>& sdf, const Eigen::Vector3d& min, const Eigen::Vector3d& max,
                    int dim);

// Up to `max_points` points on the zero level (between grid samples of opposite sign, placed by
// linear interpolation), the cells taken at an even stride: what the viewer draws of a scene.
std::vector<Eigen::Vector3d> scene_surface_points(const SceneSdf& scene, size_t max_points = 6000);

// Reads SCENE.json and SCENE_sdf.npy beside it (the file name's stem plus "_sdf.npy").
SceneSdf read_scene(const std::string& json_path);
// Writes both files atomically (experiments build synthetic scenes in this format).
void write_scene(const SceneSdf& scene, const std::string& json_path);
std::string scene_sdf_path(const std::string& json_path);

}  // namespace nrmf
