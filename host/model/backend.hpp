// Backend choice (DESIGN §4 --backend, §5): cpu, vulkan, or auto (a GPU Vulkan device when there
// is one, else the CPU path with a notice). The one entry point through which commands,
// experiments and tests get field evaluators, as a factory or as a model's FieldSet.
#pragma once

#include <functional>
#include <future>
#include <memory>
#include <string>

#include "host/model/model.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/mlp/field_set.hpp"
#include "kernels/vulkan/context.hpp"

namespace nrmf {

// Makes the evaluator of one of a model's fields on some backend.
using FieldFactory = std::function<std::unique_ptr<mlp::FieldEvaluator>(const mlp::FieldNet&, FieldKind)>;

struct BackendOptions {
  std::string name = "cpu";  // auto | cpu | vulkan
  std::string vk_device;     // INDEX or NAME (empty: NRMF_VK_DEVICE, else the first)
  bool quiet = false;        // auto's fall-back to the CPU goes unsaid
};

// With auto the Vulkan probe (about 0.2 s when the loader has to start lavapipe) runs on a thread
// of its own while the task loads and initialises; the first question waits for it.
class Backend {
 public:
  const std::string& name() const;  // "cpu" or "vulkan"
  vk::Context* context() const;     // set for vulkan
  std::unique_ptr<mlp::FieldEvaluator> make(const mlp::FieldNet& net, FieldKind kind) const;
  // The three fields of a model (the model must outlive the set: evaluators read its nets).
  FieldSet fields(const Model& model) const;
  FieldFactory factory() const;  // valid while this backend lives
  std::string device() const;    // human-readable device name

 private:
  friend Backend open_backend(const BackendOptions& o);
  void resolve() const;
  mutable std::future<std::unique_ptr<vk::Context>> probe_;
  mutable std::string name_ = "cpu";
  mutable std::unique_ptr<vk::Context> vk_;
};

// Throws nrmf::Error when vulkan is asked for and cannot be opened.
Backend open_backend(const BackendOptions& o);

// The fast CPU path's FieldSet (what tests and experiments use without a backend choice).
FieldSet cpu_field_set(const Model& model);
FieldSet make_field_set(const Model& model, const FieldFactory& make);

}  // namespace nrmf
