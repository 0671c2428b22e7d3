// Reading mined task states and turning them into field samples (host/training/task_states.hpp).
#include "host/training/task_states.hpp"

#include <cmath>
#include <filesystem>

#include "host/io/hdf5_file.hpp"
#include "kernels/error.hpp"

namespace nrmf {

namespace {

constexpr int J = kModelledJoints;

std::vector<double> read_block(const h5::File& h, const std::string& path, const std::string& name, int width, long* n) {
  if (!h.exists(name)) throw Error(path + ": no dataset '" + name + "' (task states need theta, omega and acc)");
  std::vector<long> shape;
  std::vector<double> v = h.read_doubles(name, &shape);
  if (shape.size() != 3 || shape[1] != J || shape[2] != width)
    throw Error(path + ": '" + name + "' must have shape (n, " + std::to_string(J) + ", " + std::to_string(width) + ")");
  if (*n >= 0 && shape[0] != *n)
    throw Error(path + ": '" + name + "' has " + std::to_string(shape[0]) + " rows, theta " + std::to_string(*n));
  *n = shape[0];
  for (double x : v)
    if (!std::isfinite(x)) throw Error(path + ": '" + name + "' holds a non-finite value");
  return v;
}

}  // namespace

TaskStates read_task_states(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error(path + ": no such task-state file");
  const h5::File h = h5::File::open(path);
  TaskStates t;
  long n = -1;
  const std::vector<double> q = read_block(h, path, "/theta", 4, &n);
  const std::vector<double> w = read_block(h, path, "/omega", 3, &n);
  const std::vector<double> a = read_block(h, path, "/acc", 3, &n);
  t.n = n;
  t.theta.resize(size_t(n) * J);
  t.omega.resize(size_t(n) * J);
  t.acc.resize(size_t(n) * J);
  for (size_t i = 0; i < t.theta.size(); ++i) {
    const Quatd r{q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]};
    if (std::abs(r.norm() - 1.0) > 1e-3)
      throw Error(path + ": '/theta' row " + std::to_string(i / J) + " holds a quaternion that is not unit");
    t.theta[i] = so3::canonical_hemisphere(r.normalized());
    t.omega[i] = Eigen::Vector3d(w[3 * i], w[3 * i + 1], w[3 * i + 2]);
    t.acc[i] = Eigen::Vector3d(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
  }
  return t;
}

void append_task_states(TaskStates& to, const TaskStates& from) {
  to.n += from.n;
  to.theta.insert(to.theta.end(), from.theta.begin(), from.theta.end());
  to.omega.insert(to.omega.end(), from.omega.begin(), from.omega.end());
  to.acc.insert(to.acc.end(), from.acc.begin(), from.acc.end());
}

SampleSet task_state_samples(const TaskStates& t, FieldKind kind) {
  SampleSet s;
  s.kind = kind;
  s.n = t.n;
  s.theta = t.theta;
  if (kind != FieldKind::Pose) s.omega = t.omega;
  if (kind == FieldKind::Acceleration) s.acc = t.acc;
  s.source.assign(size_t(t.n), -1);
  s.scale.assign(size_t(t.n), kTaskStateScale);
  s.target.assign(size_t(t.n), 0.0f);
  s.source_in_data = false;
  return s;
}

}  // namespace nrmf
