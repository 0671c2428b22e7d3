// The Python module's nrmf.Model: a model file with its three fields on one backend.
// Evaluators keep scratch buffers, so one lock serialises the calls that use them: Python
// threads may share a model while every heavy call runs without the GIL.
#pragma once

#include <pybind11/pybind11.h>

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "host/model/backend.hpp"
#include "host/model/model.hpp"
#include "kernels/parallel/thread_budget.hpp"

namespace nrmf::python {

class ModelHandle {
 public:
  // path empty: the shipped model. backend: cpu | vulkan | auto.
  ModelHandle(const std::string& path, const std::string& backend, const std::string& vk_device);

  const Model& model() const { return *model_; }
  const FieldSet& fields() const { return fields_; }
  const std::string& path() const { return path_; }
  std::string backend_name() const { return backend_.name(); }
  std::string device() const { return backend_.device(); }
  // Runs a heavy call's work the one way every binding does: without the GIL, holding this
  // model's lock, with the calling thread's OpenMP count set (parallel::adapt_threads).
  template <typename F>
  auto run(F&& work) {
    pybind11::gil_scoped_release nogil;
    std::lock_guard<std::mutex> hold(lock_);
    parallel::adapt_threads();
    return work();
  }
  // The field's parameters in double, for the exact (reference) evaluation; made once.
  const std::vector<double>& params_double(FieldKind k);
  // Reused buffers for field inputs and gradients (held under lock()): a fresh 2.7 MB input at
  // batch 8192 costs its page faults on every call.
  std::vector<float>& scratch(int which, size_t size);

 private:
  std::string path_;
  std::unique_ptr<Model> model_;  // evaluators read its nets: it must not move
  Backend backend_;
  FieldSet fields_;
  std::mutex lock_;
  std::vector<double> params_double_[3];
  std::vector<float> scratch_[2];
};

std::string shipped_model_path();

}  // namespace nrmf::python
