// Backend choice for the commands (DESIGN §4 --backend, issue 4): cpu, vulkan, or auto (a GPU
// Vulkan device when there is one, else the CPU path with a notice).
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "host/cli/cli.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/vulkan/context.hpp"

namespace nrmf::cli {

struct Backend {
  std::string name;                 // "cpu" or "vulkan"
  std::unique_ptr<vk::Context> vk;  // set for vulkan
  std::unique_ptr<mlp::FieldEvaluator> make(const mlp::FieldNet& net, int kind) const;
  std::string device() const;       // human-readable device name
};

Backend open_backend(const CommonOptions& o);

}  // namespace nrmf::cli
