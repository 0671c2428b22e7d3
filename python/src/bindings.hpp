// The parts of the Python module nrmf._nrmf, one translation unit each.
#pragma once

#include <pybind11/pybind11.h>

namespace nrmf::python {

void bind_fields(pybind11::module_& m);  // fields.cpp: Model, project, integrate
void bind_motion(pybind11::module_& m);  // motion_io.cpp: Motion, read/write, convert, states
void bind_tasks(pybind11::module_& m);   // tasks.cpp: denoise, inbetween, fit2d, generate

}  // namespace nrmf::python
