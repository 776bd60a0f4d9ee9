#include "lviq/viko/pose_manifold.hpp"

namespace lviq {

Eigen::Matrix<double, 4, 3> quaternionPlusJacobian(const Quat& q) {
  // q ⊗ (v, 0) = (w v + q_v × v, −q_v·v): the vector-part columns of the left product matrix.
  Eigen::Matrix<double, 4, 3> E;
  E.topRows<3>() = q.w() * Mat3::Identity() + so3::hat(q.vec());
  E.row(3) = -q.vec().transpose();
  return 0.5 * E;
}

PoseBlock::PoseBlock(const double* x)
    : p(x[0], x[1], x[2]), q(Eigen::Map<const Eigen::Quaterniond>(x + 3).normalized()), R(q.toRotationMatrix()) {}

Pose readPose(const double* x) {
  const PoseBlock b(x);
  return {b.R, b.p};
}

void storePose(const Vec3& p, const Mat3& R, double* x) {
  Eigen::Map<Eigen::Vector3d> position(x);
  Eigen::Map<Eigen::Quaterniond> rotation(x + 3);
  position = p;
  rotation = so3::toQuaternion(R);
}

bool PoseManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const PoseBlock pose(x);
  const Eigen::Map<const Eigen::Vector3d> dp(delta), dtheta(delta + 3);
  Eigen::Map<Eigen::Vector3d> position(x_plus_delta);
  position = pose.p + dp;
  // The quaternion product keeps the sign of q (so3::toQuaternion would flip it to w ≥ 0,
  // which makes Plus discontinuous for numeric differentiation).
  const Quat dq(so3::Exp(dtheta));
  Eigen::Map<Eigen::Quaterniond>(x_plus_delta + 3) = (pose.q * dq).normalized();
  return true;
}

bool PoseManifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.topLeftCorner<3, 3>().setIdentity();
  J.bottomRightCorner<4, 3>() = quaternionPlusJacobian(PoseBlock(x).q);
  return true;
}

bool PoseManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const PoseBlock a(x), b(y);
  Eigen::Map<Eigen::Vector3d> dp(y_minus_x), dtheta(y_minus_x + 3);
  dp = b.p - a.p;
  dtheta = so3::Log(a.R.transpose() * b.R);
  return true;
}

bool PoseManifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.topLeftCorner<3, 3>().setIdentity();
  J.bottomRightCorner<3, 4>() = 4.0 * quaternionPlusJacobian(PoseBlock(x).q).transpose();
  return true;
}

}  // namespace lviq
