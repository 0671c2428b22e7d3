// nrmf.Model and its fields in Python: values and gradients of the three fields
// (DESIGN §1) batched over any leading shape, RMF-Grad (nrmf.project) and the RMF-Integrator.
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "host/model/model.hpp"
#include "kernels/error.hpp"
#include "kernels/parallel/thread_budget.hpp"
#include "host/motion/motion.hpp"
#include "kernels/projection/metric_projection.hpp"
#include "kernels/projection/rmf_grad.hpp"
#include "kernels/projection/rmf_integrator.hpp"
#include "python/src/arrays.hpp"
#include "python/src/bindings.hpp"
#include "python/src/model_handle.hpp"

namespace nrmf::python {

std::string shipped_model_path() { return std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5"; }

ModelHandle::ModelHandle(const std::string& path, const std::string& backend, const std::string& vk_device)
    : path_(path.empty() ? shipped_model_path() : path),
      model_([&] {
        std::error_code ec;
        if (!std::filesystem::exists(path_, ec))
          throw Error("no model at '" + path_ + "' (train one with: nrmf train --out " + path_ + ")");
        return std::make_unique<Model>(load_model(path_));
      }()),
      backend_(open_backend({backend, vk_device})),
      fields_(backend_.fields(*model_)) {}

const std::vector<double>& ModelHandle::params_double(FieldKind k) {
  std::vector<double>& p = params_double_[int(k)];
  if (p.empty()) p.assign(model_->field(k).params.begin(), model_->field(k).params.end());
  return p;
}

std::vector<float>& ModelHandle::scratch(int which, size_t size) {
  std::vector<float>& v = scratch_[which];
  if (v.size() < size) v.resize(size);
  return v;
}

namespace {

constexpr int J = kModelledJoints;

// The state arrays of one field: theta (...,21,4), and omega, acc (...,21,3) with its leading shape.
struct StateArrays {
  ArrayIn theta, omega, acc;
  std::vector<long> lead;
  long batch = 0;
};

// Field inputs are unit quaternions: one far from unit norm (zeros gave f 1.07, a clean pose
// scaled by 3 gave 0.65) has a value that means nothing, so it is refused; within 5 % (a float32
// pose, an optimiser's step) it is used as given. Non-finite entries are require_finite's.
void require_unit_quaternions(const ArrayIn& a) {
  constexpr double kTolerance = 0.05;
  const size_t n = a.size() / 4;
  for (size_t i = 0; i < n; ++i) {
    const double q2 = a.at(4 * i) * a.at(4 * i) + a.at(4 * i + 1) * a.at(4 * i + 1) + a.at(4 * i + 2) * a.at(4 * i + 2) +
                      a.at(4 * i + 3) * a.at(4 * i + 3);
    if (!std::isfinite(q2)) continue;
    const double norm = std::sqrt(q2);
    if (std::abs(norm - 1) > kTolerance) {
      char b[32];
      std::snprintf(b, sizeof b, "%.3g", norm);
      throw pyb::value_error(a.name + ": quaternion at " + npy::index_string(a.shape, 4 * i) + " has norm " + b +
                             "; the fields take unit quaternions (w, x, y, z): normalise them (q / |q|) first");
    }
  }
}

StateArrays state_arrays(FieldKind kind, pyb::handle theta, pyb::handle omega, pyb::handle acc) {
  StateArrays s;
  s.theta = array_in(theta, "theta");
  s.lead = require_trailing(s.theta, {J, 4});
  require_unit_quaternions(s.theta);
  if (kind != FieldKind::Pose) {
    s.omega = array_in(omega, "omega");
    require_shape(s.omega, concat(s.lead, {J, 3}));
  }
  if (kind == FieldKind::Acceleration) {
    s.acc = array_in(acc, "acc");
    require_shape(s.acc, concat(s.lead, {J, 3}));
  }
  for (const ArrayIn* a : {&s.omega, &s.acc})
    if (!a->name.empty() && a->f64 != s.theta.f64)
      throw pyb::value_error(a->name + ": expected the dtype of theta (" + (s.theta.f64 ? "float64" : "float32") + ")");
  s.batch = product(s.lead);
  return s;
}

// The finiteness checks, with the first bad value named (evaluate folds them into its input pass).
void require_finite(const StateArrays& s) {
  for (const ArrayIn* a : {&s.theta, &s.omega, &s.acc})
    if (!a->name.empty()) require_finite(*a);
}

Quatd quat_at(const ArrayIn& a, size_t i) { return {a.at(4 * i), a.at(4 * i + 1), a.at(4 * i + 2), a.at(4 * i + 3)}; }
Eigen::Vector3d vec_at(const ArrayIn& a, size_t i) { return {a.at(3 * i), a.at(3 * i + 1), a.at(3 * i + 2)}; }

// Samples [n0, n1) as field inputs from x on, in field_features' layout (the one training used):
// each quaternion as its w >= 0 representative, omega / fps, acc / fps^2 (computed in double),
// stored as Out (float: the values field_features gives; double: the exact path's input).
// Returns false when an input is not finite (then x is garbage).
template <typename In, typename Out>
bool features(FieldKind kind, const StateArrays& s, long n0, long n1, double fps, Out* x) {
  const int dim = field_in_dim(kind);
  const In* th = static_cast<const In*>(s.theta.array.data());
  const In* om = kind != FieldKind::Pose ? static_cast<const In*>(s.omega.array.data()) : nullptr;
  const In* ac = kind == FieldKind::Acceleration ? static_cast<const In*>(s.acc.array.data()) : nullptr;
  bool ok = true;
  for (long n = n0; n < n1; ++n)
    for (int j = 0; j < J; ++j) {
      const size_t i = size_t(n) * J + j;
      Out* o = x + (size_t(n - n0) * J + j) * dim;
      const Out sg = th[4 * i] < 0 ? Out(-1) : Out(1);
      for (int c = 0; c < 4; ++c) o[c] = sg * Out(th[4 * i + c]), ok &= std::isfinite(o[c]);
      for (int c = 0; om && c < 3; ++c) o[4 + c] = Out(double(om[3 * i + c]) / fps), ok &= std::isfinite(o[4 + c]);
      for (int c = 0; ac && c < 3; ++c) o[7 + c] = Out(double(ac[3 * i + c]) / (fps * fps)), ok &= std::isfinite(o[7 + c]);
    }
  return ok;
}

template <typename Out>
bool features_any(FieldKind kind, const StateArrays& s, long n0, long n1, double fps, Out* x) {
  return s.theta.f64 ? features<double>(kind, s, n0, n1, fps, x) : features<float>(kind, s, n0, n1, fps, x);
}

// Where a call's results go: numpy buffers allocated before the GIL is released.
template <typename T>
struct Outputs {
  T* f = nullptr;
  T* g[3] = {nullptr, nullptr, nullptr};  // theta, omega, acc parts
  bool tangent = true;
};

// Sample n's gradients from its input gradient gx (D values): the theta part as the body-frame
// gradient (d/dxi f(q Exp(xi)), README conventions) or as d f / d q of the quaternion as given
// (the input is q's w >= 0 representative, so the sign follows q's); omega and acc per rad/s and
// rad/s^2.
template <typename T, typename G>
void write_gradients(FieldKind kind, const StateArrays& s, long n, const G* gx, double fps, const Outputs<T>& out) {
  const int dim = field_in_dim(kind);
  for (int j = 0; j < J; ++j) {
    const size_t i = size_t(n) * J + j;
    const G* gj = gx + size_t(j) * dim;
    const Quatd q = quat_at(s.theta, i);
    const double sg = q.w < 0 ? -1.0 : 1.0;
    const Quatd dq{sg * gj[0], sg * gj[1], sg * gj[2], sg * gj[3]};
    if (out.tangent) {
      const Eigen::Vector3d b = body_gradient(q, dq);
      for (int c = 0; c < 3; ++c) out.g[0][3 * i + c] = T(b[c]);
    } else {
      T* p = out.g[0] + 4 * i;
      p[0] = T(dq.w), p[1] = T(dq.x), p[2] = T(dq.y), p[3] = T(dq.z);
    }
    for (int part = 1; part <= int(kind); ++part) {
      const double scale = part == 1 ? 1.0 / fps : 1.0 / (fps * fps);
      for (int c = 0; c < 3; ++c) out.g[part][3 * i + c] = T(gj[1 + 3 * part + c] * scale);
    }
  }
}

// Values, and with grad the gradients (write_gradients), float32 from the fast kernels or float64
// from the reference network (T = double: exact).
template <typename T>
pyb::object evaluate_as(ModelHandle& h, FieldKind kind, const StateArrays& s, bool grad, bool tangent) {
  const int D = field_in_dim(kind) * J;
  const long N = s.batch;
  const double fps = h.fields().fps;
  pyb::list arrays;
  Outputs<T> out;
  out.tangent = tangent;
  auto values = array_out<T>(s.lead);
  out.f = values.mutable_data();
  arrays.append(values);
  for (int part = 0; grad && part <= int(kind); ++part) {
    auto g = array_out<T>(concat(s.lead, {J, part == 0 && !tangent ? 4 : 3}));
    out.g[part] = g.mutable_data();
    arrays.append(g);
  }
  bool finite = true;
  h.run([&] {
    if constexpr (std::is_same_v<T, double>) {
      const mlp::FieldNet& net = h.model().field(kind);
      const double* params = h.params_double(kind).data();
#pragma omp parallel for schedule(static) if (N > 64) reduction(&& : finite)
      for (long n = 0; n < N; ++n) {
        double x[J * 10], gx[J * 10];
        finite = features_any(kind, s, n, n + 1, fps, x) && finite;
        out.f[n] = T(mlp::reference_value(net, params, x, grad ? gx : nullptr, nullptr));
        if (grad) write_gradients(kind, s, n, gx, fps, out);
      }
    } else {
      std::vector<float>& gx = h.scratch(1, grad ? size_t(N) * D : 0);
      constexpr long kBlock = 256;
      // float32 poses in the w >= 0 hemisphere are their own field input: no copy.
      const float* input = kind == FieldKind::Pose && !s.theta.f64 ? static_cast<const float*>(s.theta.array.data()) : nullptr;
      if (input) {
        bool own = true;
        const size_t n4 = size_t(N) * D;
#pragma omp parallel for schedule(static) if (N > kBlock) reduction(&& : own)
        for (size_t i = 0; i < n4; i += 4)
          own = own && input[i] >= 0 && std::isfinite(input[i]) && std::isfinite(input[i + 1]) && std::isfinite(input[i + 2]) &&
                std::isfinite(input[i + 3]);
        if (!own) input = nullptr;
      }
      if (!input) {
        std::vector<float>& x = h.scratch(0, size_t(N) * D);
#pragma omp parallel for schedule(static) if (N > kBlock) reduction(&& : finite)
        for (long b = 0; b < N; b += kBlock) finite = features_any(kind, s, b, std::min(N, b + kBlock), fps, &x[size_t(b) * D]) && finite;
        input = x.data();
      }
      if (finite && N > 0 && !grad) {
        h.fields()[kind].forward(input, int(N), out.f);
      } else if (finite && N > 0 && input == s.theta.array.data() && !tangent) {
        // The input was the poses themselves (all w >= 0): d f / d q is the input gradient as it is.
        h.fields()[kind].forward_grad(input, int(N), out.f, out.g[0]);
      } else if (finite && N > 0) {
        h.fields()[kind].forward_grad(input, int(N), out.f, gx.data());
#pragma omp parallel for schedule(static) if (N > kBlock)
        for (long n = 0; n < N; ++n) write_gradients(kind, s, n, &gx[size_t(n) * D], fps, out);
      }
    }
  });
  if (!finite) require_finite(s);
  if (!grad) return arrays[0];
  return pyb::tuple(arrays);
}

pyb::object evaluate(ModelHandle& h, FieldKind kind, pyb::handle theta, pyb::handle omega, pyb::handle acc, bool grad, bool tangent,
                     bool exact) {
  const StateArrays s = state_arrays(kind, theta, omega, acc);
  return exact ? evaluate_as<double>(h, kind, s, grad, tangent) : evaluate_as<float>(h, kind, s, grad, tangent);
}

std::vector<Quatd> unit_quats(const ArrayIn& a) {
  std::vector<Quatd> q(a.size() / 4);
  for (size_t i = 0; i < q.size(); ++i) {
    q[i] = quat_at(a, i);
    if (q[i].norm() < 1e-6) throw pyb::value_error(a.name + ": quaternion at " + npy::index_string(a.shape, 4 * i) + " has zero norm");
    q[i] = q[i].normalized();
  }
  return q;
}

std::vector<Eigen::Vector3d> vectors(const ArrayIn& a) {
  std::vector<Eigen::Vector3d> v(a.size() / 3);
  for (size_t i = 0; i < v.size(); ++i) v[i] = vec_at(a, i);
  return v;
}

pyb::array_t<double> quats_out(const std::vector<Quatd>& q, const std::vector<long>& shape) {
  auto out = array_out<double>(shape);
  double* p = out.mutable_data();
  for (size_t i = 0; i < q.size(); ++i) p[4 * i] = q[i].w, p[4 * i + 1] = q[i].x, p[4 * i + 2] = q[i].y, p[4 * i + 3] = q[i].z;
  return out;
}

pyb::dict results_dict(const std::vector<ProjectionResult>& r, const std::vector<long>& lead) {
  auto it = array_out<int32_t>(lead);
  auto f0 = array_out<double>(lead), f1 = array_out<double>(lead);
  auto conv = array_out<bool>(lead);
  for (size_t i = 0; i < r.size(); ++i) {
    it.mutable_data()[i] = r[i].iterations;
    f0.mutable_data()[i] = r[i].f_initial;
    f1.mutable_data()[i] = r[i].f_final;
    conv.mutable_data()[i] = r[i].converged;
  }
  pyb::dict d;
  d["iterations"] = it, d["f_initial"] = f0, d["f_final"] = f1, d["converged"] = conv;
  return d;
}

ProjectionOptions projection_options(double alpha, double eta, int max_iterations, double tolerance, const std::string& rule) {
  if (rule != "group" && rule != "nrdf") throw pyb::value_error("rule must be group or nrdf, found '" + rule + "'");
  if (max_iterations < 0) throw pyb::value_error("max_iterations must be at least 0");
  ProjectionOptions o;
  o.rule = rule == "nrdf" ? PoseStepRule::Nrdf : PoseStepRule::Group;
  o.alpha = alpha, o.eta = eta, o.max_iterations = max_iterations, o.tolerance = tolerance;
  return o;
}

// RMF-Grad: theta alone projects poses; with omega, the velocities given theta; with acc too,
// the accelerations given both. Returns the projected array and the per-state results.
pyb::tuple project(ModelHandle& h, pyb::handle theta, pyb::handle omega, pyb::handle acc, double alpha, double eta, int max_iterations,
                   double tolerance, const std::string& rule) {
  const FieldKind kind = !acc.is_none() ? FieldKind::Acceleration : !omega.is_none() ? FieldKind::Velocity : FieldKind::Pose;
  const StateArrays s = state_arrays(kind, theta, omega, acc);
  require_finite(s);
  const ProjectionOptions o = projection_options(alpha, eta, max_iterations, tolerance, rule);
  std::vector<Quatd> q = unit_quats(s.theta);
  std::vector<Eigen::Vector3d> w = kind != FieldKind::Pose ? vectors(s.omega) : std::vector<Eigen::Vector3d>{};
  std::vector<Eigen::Vector3d> a = kind == FieldKind::Acceleration ? vectors(s.acc) : std::vector<Eigen::Vector3d>{};
  std::vector<ProjectionResult> r;
  h.run([&] {
    const int N = int(s.batch);
    if (kind == FieldKind::Pose)
      r = project_poses(h.fields()[kind], q.data(), N, o);
    else if (kind == FieldKind::Velocity)
      r = project_motion(h.fields()[kind], kind, q.data(), nullptr, w.data(), N, h.fields().fps, o);
    else
      r = project_motion(h.fields()[kind], kind, q.data(), w.data(), a.data(), N, h.fields().fps, o);
  });
  pyb::array projected = kind == FieldKind::Pose       ? pyb::array(quats_out(q, concat(s.lead, {J, 4})))
                         : kind == FieldKind::Velocity ? pyb::array(vec3_out(w, concat(s.lead, {J, 3})))
                                                       : pyb::array(vec3_out(a, concat(s.lead, {J, 3})));
  return pyb::make_tuple(projected, results_dict(r, s.lead));
}

// rule "joints" (`nrmf project --rule joints`): the pose change that moves the motion's joints
// least, with the command's 30 steps of 8 halvings. Returns the projected motion and the results.
pyb::tuple project_joints(ModelHandle& h, const Motion& motion, int max_iterations, double tolerance) {
  motion.validate("motion");
  if (motion.joints() != kCanonicalJoints) throw pyb::value_error("motion: rule joints needs a motion on the canonical 22-joint body");
  if (max_iterations < 1) throw pyb::value_error("max_iterations must be at least 1");
  MetricProjectionOptions mo;
  mo.tolerance = tolerance;
  mo.max_iterations = max_iterations;
  mo.backtracks = 8;
  Motion m = motion;
  std::vector<ProjectionResult> r;
  h.run(
      [&] { r = project_poses_in_position_metric(h.fields()[FieldKind::Pose], m.skeleton, m.local.data(), m.root.data(), m.frames, mo); });
  return pyb::make_tuple(m, results_dict(r, {m.frames}));
}

pyb::dict integrate(ModelHandle& h, pyb::handle theta0, pyb::handle omega0, int steps, pyb::handle acc, bool project, double alpha,
                    int max_iterations, bool stop_at_pose_boundary) {
  if (steps < 1) throw pyb::value_error("steps must be at least 1, found " + std::to_string(steps));
  ArrayIn t0 = array_in(theta0, "theta0"), w0 = array_in(omega0, "omega0");
  require_shape(t0, {J, 4});
  require_shape(w0, {J, 3});
  require_finite(t0);
  require_finite(w0);
  const std::vector<Quatd> q = unit_quats(t0);
  const std::vector<Eigen::Vector3d> w = vectors(w0);
  std::vector<Eigen::Vector3d> a;
  if (!acc.is_none()) {
    ArrayIn ai = array_in(acc, "acc");
    require_shape(ai, {steps, J, 3});
    require_finite(ai);
    a = vectors(ai);
  }
  IntegratorOptions o;
  o.project = project;
  o.projection.alpha = alpha;
  o.projection.max_iterations = max_iterations;
  o.stop_at_pose_boundary = stop_at_pose_boundary;
  Rollout r;
  h.run([&] { r = nrmf::integrate(h.fields(), q.data(), w.data(), a.empty() ? nullptr : a.data(), steps, o); });
  auto floats = [](const std::vector<float>& v) {
    auto out = array_out<double>({long(v.size())});
    for (size_t i = 0; i < v.size(); ++i) out.mutable_data()[i] = v[i];
    return out;
  };
  pyb::dict d;
  d["theta"] = quats_out(r.theta, {steps + 1, J, 4});
  d["omega"] = vec3_out(r.omega, {steps + 1, J, 3});
  d["acc"] = vec3_out(r.acc, {steps, J, 3});
  d["f_pose"] = floats(r.f_pose), d["f_velocity"] = floats(r.f_velocity), d["f_acceleration"] = floats(r.f_acceleration);
  return d;
}

}  // namespace

void bind_fields(pyb::module_& m) {
  using namespace pybind11::literals;
  pyb::class_<ModelHandle, std::shared_ptr<ModelHandle>>(m, "Model",
                                                         "A model file: the three fields, their skeleton and provenance, on one backend.")
      .def(pyb::init<const std::string&, const std::string&, const std::string&>(), "path"_a = "", "backend"_a = "cpu", "vk_device"_a = "")
      .def_property_readonly("path", &ModelHandle::path)
      .def_property_readonly("backend", &ModelHandle::backend_name)
      .def_property_readonly("device", &ModelHandle::device)
      .def_property_readonly("fps", [](const ModelHandle& h) { return h.model().fps; })
      .def_property_readonly("provenance_json", [](const ModelHandle& h) { return h.model().provenance.dump(); })
      .def_property_readonly("offsets",
                             [](const ModelHandle& h) {
                               return vec3_out(h.model().skeleton.offsets, {long(h.model().skeleton.offsets.size()), 3});
                             })
      .def_property_readonly("parameter_counts",
                             [](const ModelHandle& h) {
                               return pyb::make_tuple(h.model().fields[0].param_count(), h.model().fields[1].param_count(),
                                                      h.model().fields[2].param_count());
                             })
      .def(
          "pose",
          [](ModelHandle& h, pyb::handle theta, bool grad, bool tangent, bool exact) {
            return evaluate(h, FieldKind::Pose, theta, pyb::none(), pyb::none(), grad, tangent, exact);
          },
          "theta"_a, pyb::kw_only(), "grad"_a = false, "tangent"_a = true, "exact"_a = false,
          "Pose field f_R(theta), theta (..., 21, 4); grad=True: (f, df/dtheta).")
      .def(
          "velocity",
          [](ModelHandle& h, pyb::handle theta, pyb::handle omega, bool grad, bool tangent, bool exact) {
            return evaluate(h, FieldKind::Velocity, theta, omega, pyb::none(), grad, tangent, exact);
          },
          "theta"_a, "omega"_a, pyb::kw_only(), "grad"_a = false, "tangent"_a = true, "exact"_a = false,
          "Velocity field f_w(omega | theta), omega (..., 21, 3) rad/s; grad=True: (f, df/dtheta, df/domega).")
      .def(
          "acceleration",
          [](ModelHandle& h, pyb::handle theta, pyb::handle omega, pyb::handle acc, bool grad, bool tangent, bool exact) {
            return evaluate(h, FieldKind::Acceleration, theta, omega, acc, grad, tangent, exact);
          },
          "theta"_a, "omega"_a, "acc"_a, pyb::kw_only(), "grad"_a = false, "tangent"_a = true, "exact"_a = false,
          "Acceleration field f_a(acc | theta, omega), acc (..., 21, 3) rad/s^2; grad=True: (f, df/dtheta, df/domega, df/dacc).");
  m.def("project", &project, "model"_a, "theta"_a, "omega"_a = pyb::none(), "acc"_a = pyb::none(), pyb::kw_only(), "alpha"_a = 0.05,
        "eta"_a = 0.5, "max_iterations"_a = 600, "tolerance"_a = 2e-3, "rule"_a = "group");
  m.def("project_joints", &project_joints, "model"_a, "motion"_a, pyb::kw_only(), "max_iterations"_a = 30, "tolerance"_a = 2e-3);
  m.def("integrate", &integrate, "model"_a, "theta0"_a, "omega0"_a, "steps"_a, "acc"_a = pyb::none(), pyb::kw_only(), "project"_a = true,
        "alpha"_a = 1.0, "max_iterations"_a = 3, "stop_at_pose_boundary"_a = false);
  m.def("shipped_model_path", &shipped_model_path);
}

}  // namespace nrmf::python
