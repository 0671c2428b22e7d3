// The Vulkan field evaluator behind mlp::FieldEvaluator: the whole network as one
// command buffer of per-layer dispatches, and a device-resident RMF-Grad loop (no host round trip
// per iteration). Buffers and pipelines are created once per evaluator and reused; on a discrete
// GPU they are device-local and inputs and outputs travel through staging copies (mirror.hpp).
#pragma once

#include <memory>

#include "kernels/mlp/evaluator.hpp"
#include "kernels/mlp/projection_options.hpp"
#include "kernels/vulkan/context.hpp"
#include "kernels/vulkan/device_layout.hpp"

namespace nrmf::vk {

class VulkanFieldEvaluator : public mlp::FieldEvaluator {
 public:
  // kind: which components a projection step moves (the pose's q, or the moving velocity or
  // acceleration components).
  VulkanFieldEvaluator(const mlp::FieldNet& net, Context& ctx, FieldKind kind);
  ~VulkanFieldEvaluator() override;
  const char* name() const override { return "vulkan"; }
  void forward(const float* x, int batch, float* f) override;
  void forward_grad(const float* x, int batch, float* f, float* dfdx) override;
  // Training stays on the CPU; this throws nrmf::Error.
  void backward_params(const float* x, int batch, const float* dl_df, float* f, float* grad) override;

  // The RMF-Grad loop on the device. x: batch raw feature rows, moved in place (pose: q; velocity
  // and acceleration: their moving components). Same semantics as project_poses/project_motion.
  std::vector<ProjectionResult> project(float* x, int batch, const ProjectionOptions& o);
  // The evaluator interface's projections, run by project() on feature rows; the kind must be
  // this evaluator's.
  std::vector<ProjectionResult> project_poses(Quatd* theta, int batch, const ProjectionOptions& o) override;
  std::vector<ProjectionResult> project_motion(FieldKind kind, const Quatd* theta, const Eigen::Vector3d* omega, Eigen::Vector3d* v,
                                               int batch, double fps, const ProjectionOptions& o) override;
  // Device time of the last call (timestamp queries; all its submissions), copies included and
  // the dispatches alone; -1 where the queue has no timestamps.
  double device_seconds() const;
  double compute_seconds() const;
  uint32_t capacity() const;  // samples per submission
  bool staged() const;        // device-local buffers behind staging copies

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The factory behind `--backend vulkan` (host/model/backend.hpp).
std::unique_ptr<mlp::FieldEvaluator> make_vulkan_evaluator(const mlp::FieldNet& net, Context& ctx, FieldKind kind);

}  // namespace nrmf::vk
