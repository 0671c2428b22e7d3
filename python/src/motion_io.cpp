// nrmf.Motion and motion I/O in Python: the canonical motion as arrays, BVH and
// AMASS npz in and out through the CLI's readers and writers, and the states of DESIGN §2.
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include "host/import/amass.hpp"
#include "host/import/import.hpp"
#include "host/import/rig_out.hpp"
#include "host/import/smpl_model.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/motion_formats.hpp"
#include "host/motion/states.hpp"
#include "host/tto/task_report.hpp"
#include "host/report/viewer.hpp"
#include "kernels/error.hpp"
#include "kernels/so3/so3.hpp"
#include "python/src/arrays.hpp"
#include "python/src/bindings.hpp"
#include "python/src/motion_convert.hpp"

namespace nrmf::python {

Motion motion_from_arrays(pyb::handle root_obj, pyb::handle rotations_obj, pyb::handle offsets_obj, double fps) {
  const ArrayIn root = array_in(root_obj, "root"), rot = array_in(rotations_obj, "rotations");
  require_shape(root, {-1, 3});
  const long T = root.shape[0];
  require_shape(rot, {T, kCanonicalJoints, 4});
  require_finite(root);
  require_finite(rot);
  if (!(fps > 0)) throw pyb::value_error("fps must be positive");
  Motion m;
  m.skeleton = canonical_body();
  if (!offsets_obj.is_none()) {
    const ArrayIn off = array_in(offsets_obj, "offsets");
    require_shape(off, {kCanonicalJoints, 3});
    require_finite(off);
    for (int j = 0; j < kCanonicalJoints; ++j) m.skeleton.offsets[j] = {off.at(3 * j), off.at(3 * j + 1), off.at(3 * j + 2)};
  }
  m.fps = fps;
  m.frames = int(T);
  m.root.resize(size_t(T));
  m.local.resize(size_t(T) * kCanonicalJoints);
  for (long t = 0; t < T; ++t) m.root[size_t(t)] = {root.at(3 * t), root.at(3 * t + 1), root.at(3 * t + 2)};
  for (size_t i = 0; i < m.local.size(); ++i) {
    Quatd q{rot.at(4 * i), rot.at(4 * i + 1), rot.at(4 * i + 2), rot.at(4 * i + 3)};
    // float32 rotations are unit to about 1e-7 and are renormalised; further off is an error,
    // not rounding; unit ones are kept bit for bit.
    const double off = std::abs(q.norm() - 1.0);
    if (off > 1e-12 && off <= 1e-3) q = q.normalized();
    m.local[i] = so3::canonical_hemisphere(q);
  }
  m.validate("rotations");
  return m;
}

pyb::array_t<double> rotations_array(const Motion& m) {
  auto out = array_out<double>({m.frames, m.joints(), 4});
  double* p = out.mutable_data();
  for (size_t i = 0; i < m.local.size(); ++i) {
    const Quatd& q = m.local[i];
    p[4 * i] = q.w, p[4 * i + 1] = q.x, p[4 * i + 2] = q.y, p[4 * i + 3] = q.z;
  }
  return out;
}

pyb::array_t<double> joints_array(const Motion& m) { return vec3_out(m.joint_positions(), {m.frames, m.joints(), 3}); }

pyb::object json_to_python(const nlohmann::json& j) { return pyb::module_::import("json").attr("loads")(j.dump()); }

namespace {

pyb::tuple states(const Motion& m) {
  const MotionStates st = compute_states(m);
  const int J = st.joints;
  auto theta = array_out<double>({st.frames, J, 4});
  double* p = theta.mutable_data();
  for (size_t i = 0; i < st.theta.size(); ++i) {
    const Quatd& q = st.theta[i];
    p[4 * i] = q.w, p[4 * i + 1] = q.x, p[4 * i + 2] = q.y, p[4 * i + 3] = q.z;
  }
  return pyb::make_tuple(theta, vec3_out(st.omega, {std::max(0, st.frames - 1), J, 3}),
                         vec3_out(st.acc, {std::max(0, st.frames - 2), J, 3}));
}

}  // namespace

void bind_motion(pyb::module_& m) {
  using namespace pybind11::literals;
  pyb::class_<Motion>(m, "Motion", "A motion on the canonical 22-joint body (DESIGN §2 conventions).")
      .def(pyb::init(&motion_from_arrays), "root"_a, "rotations"_a, "offsets"_a = pyb::none(), "fps"_a = kInternalFps)
      .def_property_readonly("frames", [](const Motion& x) { return x.frames; })
      .def_property_readonly("fps", [](const Motion& x) { return x.fps; })
      .def_property_readonly("names", [](const Motion& x) { return x.skeleton.names; })
      .def_property_readonly("parents", [](const Motion& x) { return x.skeleton.parents; })
      .def_property_readonly("root",
                             [](const Motion& x) {
                               return vec3_out(x.root, {x.frames, 3});
                             })
      .def_property_readonly("rotations", &rotations_array)
      .def_property_readonly("offsets",
                             [](const Motion& x) {
                               return vec3_out(x.skeleton.offsets, {x.joints(), 3});
                             })
      .def("joints", &joints_array)
      .def(
          "_vertices",
          [](const Motion& x, const std::string& body, const std::vector<double>& betas) {
            // The body model's mesh skinned by the motion's rotations, the pelvis where the motion
            // has it (docs/benchmarks.md "Bodies"); betas shape the body (none: its template).
            const std::shared_ptr<const SmplModel> model = cached_smpl_model(body);
            std::vector<Eigen::Vector3d> v;
            {
              pyb::gil_scoped_release nogil;
              v = motion_vertices(*model, shape_smpl(*model, betas), x);
            }
            return vec3_out(v, {x.frames, model->vertices, 3});
          },
          "body"_a, "betas"_a = std::vector<double>{}, "(frames, V, 3) vertices of an SMPL-family body model .npz posed by this motion")
      .def("__repr__", [](const Motion& x) {
        return "<nrmf.Motion " + std::to_string(x.frames) + " frames at " + std::to_string(int(x.fps)) + " fps>";
      });
  m.def(
      "_body_faces",
      [](const std::string& body) {
        const std::shared_ptr<const SmplModel> model = cached_smpl_model(body);
        pyb::array_t<int> out({long(model->faces.size() / 3), 3L});
        std::copy(model->faces.begin(), model->faces.end(), out.mutable_data());
        return out;
      },
      "body"_a, "(F, 3) vertex indices of an SMPL-family body model's triangles");
  m.def(
      "convert",
      [](const std::string& path, const std::string& skeleton, const std::string& joint_map) {
        Imported im;
        {
          pyb::gil_scoped_release nogil;
          im = import_file(path, false, skeleton, joint_map);
        }
        return pyb::make_tuple(std::move(im.motion), json_to_python(im.report.to_json()));
      },
      "path"_a, "skeleton"_a = "", "map"_a = "");
  // rig: a BVH whose own skeleton the motion is written on (`--out OUT.bvh` of the commands);
  // own: the motion is one of its own (generated, fitted) rather than that file's clip changed.
  m.def(
      "write_bvh",
      [](const Motion& x, const std::string& path, const std::string& rig, const std::string& joint_map, bool own) {
        x.validate(path);
        if (rig.empty()) return bvh::write(to_bvh(x), path);
        if (x.joints() != kCanonicalJoints) throw Error(path + ": only a canonical motion goes onto a rig");
        const bvh::File file = bvh::read(rig);
        Imported im;
        if (joint_map.empty()) {
          im = import_bvh(file, rig);
        } else {
          const SourceProfile p = read_joint_map(joint_map);
          im = import_bvh(file, rig, false, &p);
        }
        RigOutOptions o;
        o.new_motion = own;
        bvh::write(onto_source_rig(file, im, x, o).file, path);
      },
      "motion"_a, "path"_a, "rig"_a = "", "map"_a = "", "own"_a = false);
  m.def(
      "write_npz",
      [](const Motion& x, const std::string& path) {
        x.validate(path);
        io::write_file_atomic(path, amass_npz_bytes(x));
      },
      "motion"_a, "path"_a);
  m.def("states", &states, "motion"_a);
  // nrmf.view: the viewer page of `nrmf view` for Motions (bone axes too) and joint arrays.
  m.def(
      "write_view",
      [](const std::string& path, const pyb::list& items, const std::vector<std::string>& names, const std::string& title, bool overlay) {
        std::vector<report::Track> tracks;
        size_t frames = SIZE_MAX;
        for (size_t k = 0; k < items.size(); ++k) {
          const std::string name = k < names.size() ? names[k] : "motion " + std::to_string(k);
          if (pyb::isinstance<Motion>(items[k])) {
            const Motion& x = items[k].cast<const Motion&>();
            x.validate(name);
            tracks.push_back(tto::motion_track(name, report::track_color(k), x));
          } else {
            tracks.push_back({name, report::track_color(k), joints_from_array(to_npy(array_in(items[k], name)), -1, name), {}});
          }
          if (tracks.back().joints.empty()) throw Error(name + ": no frames to show");
          frames = std::min(frames, tracks.back().joints.size() / kCanonicalJoints);
        }
        if (tracks.empty()) throw pyb::value_error("view: nothing to show");
        for (auto& t : tracks) {
          t.joints.resize(frames * kCanonicalJoints);
          if (!t.rotations.empty()) t.rotations.resize(frames * kCanonicalJoints);
        }
        report::Scene scene = report::body_scene(canonical_body(), title, std::to_string(tracks.size()) + " motions.", std::move(tracks));
        scene.side_by_side = !overlay && scene.tracks.size() > 1;
        io::write_file_atomic(path, report::viewer_html(scene));
      },
      "path"_a, "items"_a, "names"_a, "title"_a, "overlay"_a);
}

}  // namespace nrmf::python
