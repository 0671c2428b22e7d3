// The model file (docs/model-format.md): the three field networks with their normalisation,
// the skeleton, conventions and distance definitions, and the training provenance.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "kernels/mlp/field_kind.hpp"
#include "host/priors/motion_library.hpp"
#include "host/io/hdf5_file.hpp"
#include "host/motion/motion.hpp"
#include "kernels/mlp/evaluator.hpp"
#include "kernels/mlp/field_net.hpp"
#include "kernels/priors/rotation_prior.hpp"
#include "kernels/priors/trajectory_field.hpp"
#include "kernels/priors/window_denoiser.hpp"
#include "kernels/priors/window_prior.hpp"

namespace nrmf {

struct Model {
  Skeleton skeleton = canonical_body();
  double fps = kInternalFps;
  std::array<mlp::FieldNet, 3> fields;  // indexed by FieldKind
  nlohmann::json provenance = nlohmann::json::object();
  RotationPrior rotation_prior;    // optional group /rotation_prior (host/priors/rotation_prior)
  WindowPrior window_prior;        // optional group /window_prior (host/priors/window_prior)
  TrajectoryField trajectory;      // optional group /trajectory_field (host/training/trajectory_training)
  WindowDenoiser window_denoiser;  // optional group /window_denoiser (host/training/window_denoiser_training)
  // Optional group /motion_library (host/priors/motion_library): the training trials' joints for
  // in-betweening by motion matching, read on first use (it is the model's largest part).
  std::shared_ptr<const MotionLibrary> motion_library;

  mlp::FieldNet& field(FieldKind k) { return fields[size_t(k)]; }
  const mlp::FieldNet& field(FieldKind k) const { return fields[size_t(k)]; }
};

// 2: every field group carries `weights_crc32`, verified on load.
constexpr int kModelFormatVersion = 2;
constexpr const char* kConventions =
    "units metres, seconds, radians; Y up; 30 fps; quaternions (w,x,y,z), w >= 0; local rotations relative "
    "to the parent; right perturbations plus(R,xi) = R Exp(xi); omega_t = Log(R_t^T R_{t+1}) fps (body frame, "
    "forward difference); a_t = (omega_{t+1} - omega_t) fps";
constexpr const char* kDistances =
    "pose: mean_j arccos|<q_j,q'_j>| (half angle); velocity: mean_j |w_j - w'_j| / fps; acceleration: "
    "mean_j |a_j - a'_j| / fps^2; means over the 21 non-root joints";

void save_model(const Model& m, const std::string& path);  // atomic
// Validates structure, shapes and finiteness; errors name the file and the offending part.
Model load_model(const std::string& path);

// Writes/reads one network under `group` (used by the model and by training checkpoints).
class NetIo {
 public:
  // CRC-32 (zlib) of the float32 bytes of the parameters, then input_mean, then input_scale.
  static uint32_t checksum(const mlp::FieldNet& net);
  static void write(h5::File& file, const std::string& group, const mlp::FieldNet& net);
  static mlp::FieldNet read(const h5::File& file, const std::string& group, const std::string& what);
};

}  // namespace nrmf
