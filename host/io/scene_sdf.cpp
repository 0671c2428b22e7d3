// PROX-format scene SDF grids: reading, writing and trilinear lookup (scene_sdf.hpp).
#include "host/io/scene_sdf.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sys/mman.h>

#include "host/io/npy.hpp"
#include "host/io/json_text.hpp"
#include "host/io/text_file.hpp"
#include "kernels/error.hpp"

namespace nrmf {

template <typename T>
T* GridAllocator<T>::allocate(size_t n) {
  constexpr size_t kHuge = size_t(2) << 20;
  const size_t bytes = n * sizeof(T);
  if (bytes < kHuge) {
    if (void* p = std::malloc(std::max<size_t>(bytes, 1))) return static_cast<T*>(p);
    throw std::bad_alloc();
  }
  void* p = std::aligned_alloc(kHuge, (bytes + kHuge - 1) / kHuge * kHuge);
  if (!p) throw std::bad_alloc();
  madvise(p, bytes, MADV_HUGEPAGE);
  return static_cast<T*>(p);
}
template struct GridAllocator<float>;

double SceneSdf::distance(const Eigen::Vector3d& p, Eigen::Vector3d* grad) const {
  const int D = dim;
  const Eigen::Vector3d span = max - min;
  int i0[3];
  double f[3], scale[3];
  bool inside[3];
  for (int a = 0; a < 3; ++a) {
    const double u = (p[a] - min[a]) / span[a] * (D - 1);
    inside[a] = u > 0 && u < D - 1;
    const double c = std::clamp(u, 0.0, double(D - 1));
    i0[a] = std::min(int(c), D - 2);
    f[a] = c - i0[a];
    scale[a] = (D - 1) / span[a];
  }
  auto at = [&](int di, int dj, int dk) { return double(values[(size_t(i0[0] + di) * D + size_t(i0[1] + dj)) * D + size_t(i0[2] + dk)]); };
  double c[2][2][2];
  for (int di = 0; di < 2; ++di)
    for (int dj = 0; dj < 2; ++dj)
      for (int dk = 0; dk < 2; ++dk) c[di][dj][dk] = at(di, dj, dk);
  // Along z, then y, then x.
  double cz[2][2], cyz[2];
  for (int di = 0; di < 2; ++di) {
    for (int dj = 0; dj < 2; ++dj) cz[di][dj] = c[di][dj][0] + f[2] * (c[di][dj][1] - c[di][dj][0]);
    cyz[di] = cz[di][0] + f[1] * (cz[di][1] - cz[di][0]);
  }
  const double v = cyz[0] + f[0] * (cyz[1] - cyz[0]);
  if (grad) {
    const double dx = cyz[1] - cyz[0];
    double dy = 0, dz = 0;
    for (int di = 0; di < 2; ++di) {
      const double wx = di ? f[0] : 1 - f[0];
      dy += wx * (cz[di][1] - cz[di][0]);
      for (int dj = 0; dj < 2; ++dj) dz += wx * (dj ? f[1] : 1 - f[1]) * (c[di][dj][1] - c[di][dj][0]);
    }
    *grad = Eigen::Vector3d(inside[0] ? dx * scale[0] : 0, inside[1] ? dy * scale[1] : 0, inside[2] ? dz * scale[2] : 0);
  }
  return v;
}

void SceneSdf::validate(const std::string& source, bool check_values) const {
  if (dim < 2) throw Error(source + ": dim must be at least 2, found " + std::to_string(dim));
  if (values.size() != size_t(dim) * dim * dim)
    throw Error(source + ": the grid holds " + std::to_string(values.size()) + " values, dim " + std::to_string(dim) + " needs " +
                std::to_string(size_t(dim) * dim * dim));
  if (!min.allFinite() || !max.allFinite() || !((max - min).array() > 0).all())
    throw Error(source + ": max must exceed min along every axis");
  for (size_t i = 0; check_values && i < values.size(); ++i)
    if (!std::isfinite(values[i])) throw Error(source + ": value " + std::to_string(i) + " of the grid is not finite");
}

SceneSdf sample_sdf(const std::function<double(const Eigen::Vector3d&)>& sdf, const Eigen::Vector3d& min, const Eigen::Vector3d& max,
                    int dim) {
  SceneSdf s;
  s.min = min, s.max = max, s.dim = dim;
  s.values.resize(size_t(dim) * dim * dim);
  const Eigen::Vector3d step = (max - min) / (dim - 1);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < dim; ++i)
    for (int j = 0; j < dim; ++j)
      for (int k = 0; k < dim; ++k)
        s.values[(size_t(i) * dim + j) * dim + k] = float(sdf(min + Eigen::Vector3d(i * step.x(), j * step.y(), k * step.z())));
  return s;
}

std::vector<Eigen::Vector3d> scene_surface_points(const SceneSdf& s, size_t max_points) {
  const int D = s.dim;
  const Eigen::Vector3d step = (s.max - s.min) / (D - 1);
  auto value = [&](int i, int j, int k) { return double(s.values[(size_t(i) * D + j) * D + k]); };
  std::vector<Eigen::Vector3d> all;
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j)
      for (int k = 0; k < D; ++k) {
        const double v = value(i, j, k);
        const int next[3][3] = {{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}};
        for (int a = 0; a < 3; ++a) {
          if (next[a][0] >= D || next[a][1] >= D || next[a][2] >= D) continue;
          const double w = value(next[a][0], next[a][1], next[a][2]);
          if ((v < 0) == (w < 0)) continue;
          Eigen::Vector3d p = s.min + Eigen::Vector3d(i * step.x(), j * step.y(), k * step.z());
          p[a] += step[a] * v / (v - w);
          all.push_back(p);
        }
      }
  if (all.size() <= max_points) return all;
  std::vector<Eigen::Vector3d> out;
  const double stride = double(all.size()) / double(max_points);
  for (size_t n = 0; n < max_points; ++n) out.push_back(all[size_t(double(n) * stride)]);
  return out;
}

namespace {

// "[i,j,k]" (or "[n]" for a flat grid): npy::index_string would name frames and joints.
std::string grid_index(const std::vector<long>& shape, size_t flat) {
  std::vector<size_t> at(shape.size());
  for (size_t d = shape.size(); d-- > 0;) at[d] = flat % size_t(shape[d]), flat /= size_t(shape[d]);
  std::string out = "[";
  for (size_t d = 0; d < at.size(); ++d) {
    if (d) out += ',';
    out += std::to_string(at[d]);
  }
  return out + "]";
}

}  // namespace

std::string scene_sdf_path(const std::string& json_path) {
  const std::filesystem::path p(json_path);
  return (p.parent_path() / (p.stem().string() + "_sdf.npy")).string();
}

SceneSdf read_scene(const std::string& json_path) {
  const nlohmann::json j = io::parse_json_object(io::read_file(json_path), json_path);
  SceneSdf s;
  auto corner = [&](const char* key) {
    if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3)
      throw Error(json_path + ": '" + key + "' must be an array of 3 numbers");
    Eigen::Vector3d v;
    for (int a = 0; a < 3; ++a) {
      if (!j[key][a].is_number()) throw Error(json_path + ": '" + key + "' must be an array of 3 numbers");
      v[a] = j[key][a].get<double>();
    }
    return v;
  };
  s.min = corner("min");
  s.max = corner("max");
  if (!j.contains("dim") || !j["dim"].is_number_integer()) throw Error(json_path + ": 'dim' must be an integer");
  const long dim = j["dim"].get<long>();
  if (dim < 2 || dim > 2048) throw Error(json_path + ": 'dim' must lie in [2, 2048], found " + std::to_string(dim));
  s.dim = int(dim);
  const std::string npy_path = scene_sdf_path(json_path);
  const npy::Header h = npy::read_header(npy_path);
  const long n = dim * dim * dim;
  const bool flat = h.shape.size() == 1 && h.shape[0] == n;
  const bool cube = h.shape.size() == 3 && h.shape[0] == dim && h.shape[1] == dim && h.shape[2] == dim;
  if (!flat && !cube)
    throw Error(npy_path + ": expected shape (" + std::to_string(n) + ",) or (" + std::to_string(dim) + "," + std::to_string(dim) + "," +
                std::to_string(dim) + "), found " + npy::shape_string(h.shape));
  s.values.resize(size_t(n));
  npy::read_values(npy_path, h, s.values.data());
  for (size_t i = 0; i < s.values.size(); ++i)
    if (!std::isfinite(s.values[i]))
      throw Error(npy_path + ": value at " + grid_index(h.shape, i) + " is " + (std::isnan(s.values[i]) ? "NaN" : "infinite"));
  s.validate(json_path, false);  // the values were checked as they were read, naming the grid's file
  return s;
}

void write_scene(const SceneSdf& s, const std::string& json_path) {
  s.validate(json_path);
  npy::Array a;
  a.shape = {s.dim, s.dim, s.dim};
  a.data.assign(s.values.begin(), s.values.end());
  const nlohmann::json j = {{"min", {s.min.x(), s.min.y(), s.min.z()}}, {"max", {s.max.x(), s.max.y(), s.max.z()}}, {"dim", s.dim}};
  io::write_file_atomic(scene_sdf_path(json_path), npy::format(a));
  io::write_file_atomic(json_path, j.dump(2) + "\n");
}

}  // namespace nrmf
