// The fibre of a pose: the rotations that leave every joint where it is. A joint
// whose children lie along one bone twists about it, a joint with no child away from it turns
// freely, and each child turns back by the same rotation. Shared by both fibre fits.
#pragma once

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "kernels/skeleton/forward_kinematics.hpp"

namespace nrmf {

enum class FibreKind { Fixed, Twist, Free };

// Per modelled joint m (canonical joint m + 1): its kind, its children (all of them: each turns
// back) and, for a Twist joint, the unit axis in its own frame.
struct Fibre {
  std::vector<FibreKind> kind;
  std::vector<std::vector<int>> children;
  std::vector<Eigen::Vector3d> axis;
  // The coordinates of one frame's fibre as a flat vector: (modelled joint, dimension), one angle
  // per Twist joint and a body-frame rotation vector per Free one, in joint order.
  std::vector<std::pair<int, int>> slots;
  // The right turn of joint m that slot i makes per unit (its twist axis or a body axis).
  Eigen::Vector3d direction(size_t i) const;
};

// Throws Error unless the skeleton has the modelled joints plus the root.
Fibre fibre_of(const Skeleton& s);

// Moves one frame's J rotations by the fibre step z (per modelled joint: the twist angle in
// z[m].x() for a Twist joint, a rotation vector for a Free one) times `scale`.
void move_in_fibre(const Fibre& fb, const std::vector<Eigen::Vector3d>& z, double scale, Quatd* q);
// The same with the step in slot order; throws Error when dz has the wrong size.
void move_in_fibre(const Fibre& fb, const Eigen::VectorXd& dz, Quatd* q);

}  // namespace nrmf
