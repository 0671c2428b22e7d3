// Batched forward kinematics over (frames x joints) and the position Jacobian of one frame
// (DESIGN §2: G_j = G_parent R_j, p_j = p_parent + G_parent o_j; right perturbations of R_j).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "kernels/skeleton/skeleton.hpp"
#include "kernels/so3/so3.hpp"

namespace nrmf {

using Quatd = so3::Quat<double>;

// local: frames*J local rotations (joint 0 is the root orientation), root: frames translations.
// positions: frames*J outputs; globals: frames*J outputs or nullptr.
void forward_kinematics(const Skeleton& skel, int frames, const Eigen::Vector3d* root, const Quatd* local, Eigen::Vector3d* positions,
                        Quatd* globals = nullptr);

// Column layout of a frame's position Jacobian (rows: 3*J joint positions, x/y/z per joint).
struct FkJacobianLayout {
  int joints;
  int rotation(int k) const { return 3 * k; }                  // right perturbation of local rotation k (k=0: root)
  int translation() const { return 3 * joints; }               // root translation
  int bone_length(int m) const { return 3 * joints + 3 + m; }  // |offset_m| along its rest direction
  int cols() const { return 3 * joints + 3 + joints; }
  int rows() const { return 3 * joints; }
};

// d p / d (xi_k, t_root, l_m). Bones of zero length (and the root's) have a zero column.
Eigen::MatrixXd position_jacobian(const Skeleton& skel, const Eigen::Vector3d& root, const Quatd* local);

// One frame's J^T r without forming J: from the frame's positions P and global rotations G (as
// forward_kinematics writes them) and r = dE/dp (J vectors), adds dE/dxi_k to rot (J), dE/dt to
// root and dE/dl_m to bone (J). O(J) by subtree sums instead of the O(J^2) dense product.
void add_position_gradient(const Skeleton& skel, const Eigen::Vector3d* P, const Quatd* G, const Eigen::Vector3d* r, Eigen::Vector3d* rot,
                           Eigen::Vector3d& root, double* bone);

// One frame's normal matrix A^T A (3 J + 3 square: the rotation and root-translation columns of
// position_jacobian, no bone lengths) without forming A: joint k's rotation moves each strict
// descendant i by B_ik = -[p_i - p_k]x G_k, so block (k, l) sums B_ik^T B_il over the joints below
// both. O(J depth^2) 3x3 products instead of the dense O(J^3) product. weights (J, may be null):
// joint i's rows weighted by weights[i] (A^T W A).
Eigen::MatrixXd position_normal_matrix(const Skeleton& skel, const Eigen::Vector3d& root, const Quatd* local,
                                       const double* weights = nullptr);
// The same from the frame's positions P and global rotations G (forward_kinematics' outputs).
Eigen::MatrixXd position_normal_matrix(const Skeleton& skel, const Eigen::Vector3d* P, const Quatd* G, const double* weights = nullptr);
// A^T r over the same columns (3 J rotations, then the root translation), by
// add_position_gradient's subtree sums: what a Gauss-Newton step on these columns needs beside
// the normal matrix.
Eigen::VectorXd position_gradient_vector(const Skeleton& skel, const Eigen::Vector3d* P, const Quatd* G, const Eigen::Vector3d* r);

}  // namespace nrmf
