// Motions between nrmf::Motion and Python (motion_io.cpp), for the task bindings too.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <pybind11/numpy.h>

#include "host/motion/motion.hpp"

namespace nrmf::python {

// root (T,3), rotations (T,22,4) local quaternions (w,x,y,z), offsets (22,3) or None (the
// canonical body's); checked with the CLI's words.
Motion motion_from_arrays(pybind11::handle root, pybind11::handle rotations, pybind11::handle offsets, double fps);
pybind11::array_t<double> rotations_array(const Motion& m);  // (T,22,4)
pybind11::array_t<double> joints_array(const Motion& m);     // (T,22,3) by forward kinematics
pybind11::object json_to_python(const nlohmann::json& j);    // metrics and reports as dicts

}  // namespace nrmf::python
