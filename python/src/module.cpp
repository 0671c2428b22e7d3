// The Python module nrmf._nrmf: nrmf::Error is nrmf.Error (a ValueError), threads are
// chosen as the CLI's --threads chooses them; the parts are bound in their own files.
#include <omp.h>

#include "kernels/error.hpp"
#include "kernels/parallel/thread_budget.hpp"
#include "python/src/bindings.hpp"

PYBIND11_MODULE(_nrmf, m) {
  namespace pyb = pybind11;
  using namespace pybind11::literals;
  m.doc() = "nrmf's C++ engine (the package nrmf wraps it with docstrings)";
  pyb::register_exception<nrmf::Error>(m, "Error", PyExc_ValueError);
  m.attr("__version__") = NRMF_VERSION;
  m.def(
      "set_threads",
      [](int n) {
        if (n < 0) throw pyb::value_error("threads must be at least 0 (0: adapt to the machine's load), found " + std::to_string(n));
        nrmf::parallel::request_threads(n);
      },
      "threads"_a);
  m.def("requested_threads", [] { return nrmf::parallel::requested_threads(); });
  m.def("threads", [] {
    nrmf::parallel::adapt_threads();
    return omp_get_max_threads();
  });
  nrmf::python::bind_fields(m);
  nrmf::python::bind_motion(m);
  nrmf::python::bind_tasks(m);
}
