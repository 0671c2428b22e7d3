// Backend choice for the commands (DESIGN §4 --backend, issue 4): cpu, vulkan, or auto (a GPU
// Vulkan device when there is one, else the CPU path with a notice).
#pragma once

#include <functional>
#include <future>
#include <memory>
#include <string>

#include "host/cli/cli.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/vulkan/context.hpp"

namespace nrmf::cli {

// With --backend auto the Vulkan probe (about 0.2 s when the loader has to start lavapipe) runs on
// a thread of its own while the task loads and initialises; the first question waits for it.
class Backend {
 public:
  const std::string& name() const;  // "cpu" or "vulkan"
  vk::Context* context() const;     // set for vulkan
  std::unique_ptr<mlp::FieldEvaluator> make(const mlp::FieldNet& net, int kind) const;
  std::string device() const;       // human-readable device name

 private:
  friend Backend open_backend(const CommonOptions& o);
  void resolve() const;
  mutable std::future<std::unique_ptr<vk::Context>> probe_;
  mutable std::string name_ = "cpu";
  mutable std::unique_ptr<vk::Context> vk_;
};

Backend open_backend(const CommonOptions& o);

}  // namespace nrmf::cli
