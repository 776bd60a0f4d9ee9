#pragma once
// Poses in the VIKO window (body poses T_w_b and camera extrinsics T_b_c, eq. 1) as Ceres
// parameter blocks: 7-vectors (p, q) with q stored x, y, z, w (Eigen's order), and the
// right perturbation of so3.hpp on the tangent (δp, δθ):
//   p ⊞ δp = p + δp,   R ⊞ δθ = R·Exp(δθ).
// Ceres' EigenQuaternionManifold perturbs on the left with half angles; this one matches the
// conventions every other module uses.
#include <Eigen/Core>
#include <ceres/manifold.h>

#include "lviq/math/se3.hpp"
#include "lviq/math/so3.hpp"

namespace lviq {

class PoseManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  /// 7x6, row-major.
  bool PlusJacobian(const double* x, double* jacobian) const override;
  /// (p_y − p_x, Log(R_xᵀ R_y)).
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  /// 6x7, row-major; MinusJacobian · PlusJacobian = I.
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

/// ∂q/∂δθ of q ⊞ δθ = q ⊗ (δθ/2, 1) at δθ = 0: 4x3, rows x, y, z, w. Its columns are
/// orthogonal to q and of norm 1/2.
Eigen::Matrix<double, 4, 3> quaternionPlusJacobian(const Quat& q);

/// A factor's Jacobian w.r.t. a pose's tangent (δp, δθ), rows x 6, turned into the Jacobian
/// w.r.t. the 7 stored numbers that Ceres asks for. Rotations are read from the normalized
/// quaternion, so the derivative along q itself is zero and the lift is exact:
///   J_ambient = [J_δp, 4·J_δθ·Eᵀ] with E = quaternionPlusJacobian(q), and J_ambient·PlusJacobian = J.
template <int Rows>
Eigen::Matrix<double, Rows, 7> liftPoseJacobian(const Eigen::Matrix<double, Rows, 6>& tangent, const Quat& q) {
  Eigen::Matrix<double, Rows, 7> ambient;
  ambient.template leftCols<3>() = tangent.template leftCols<3>();
  ambient.template rightCols<4>() = 4.0 * tangent.template rightCols<3>() * quaternionPlusJacobian(q).transpose();
  return ambient;
}

/// Reads a stored pose: position and rotation matrix (from the normalized quaternion).
struct PoseBlock {
  explicit PoseBlock(const double* x);
  Vec3 p;
  Quat q;  ///< normalized
  Mat3 R;
};

/// A stored pose as a Pose (R, t).
Pose readPose(const double* x);

/// Stores (p, R) into a 7-vector.
void storePose(const Vec3& p, const Mat3& R, double* x);

}  // namespace lviq
