#include "lviq/viko/stereo_reprojection_factor.hpp"

#include <memory>

#include "lviq/viko/zero_evaluation.hpp"

namespace lviq {
namespace {

using Mat36 = Eigen::Matrix<double, 3, 6>;
using Mat23 = Eigen::Matrix<double, 2, 3>;

// The chain of eq. 14 from the anchor bearing to camera `target` of frame j, with the
// derivatives of the point w.r.t. every tangent it depends on.
struct TwoFramePoint {
  Vec3 p;  // in the target camera
  Mat36 d_pose_i, d_pose_j, d_anchor_ext, d_target_ext;
  Vec3 d_inverse_depth;
};

TwoFramePoint twoFramePoint(const Vec3& u, double lambda, const PoseBlock& Ti, const PoseBlock& Tj,
                            const PoseBlock& anchor_ext, const PoseBlock& target_ext) {
  const Vec3 p_ca = u / lambda;
  const Vec3 p_bi = anchor_ext.R * p_ca + anchor_ext.p;
  const Vec3 p_w = Ti.R * p_bi + Ti.p;
  const Vec3 p_bj = Tj.R.transpose() * (p_w - Tj.p);
  TwoFramePoint out;
  out.p = target_ext.R.transpose() * (p_bj - target_ext.p);
  const Mat3 M = target_ext.R.transpose() * Tj.R.transpose();  // world -> target camera
  const Mat3 A = M * Ti.R;                                     // body i -> target camera
  const Mat3 B = A * anchor_ext.R;                             // anchor camera -> target camera
  out.d_pose_i << M, -A * so3::hat(p_bi);
  out.d_pose_j << -M, target_ext.R.transpose() * so3::hat(p_bj);
  out.d_anchor_ext << A, -B * so3::hat(p_ca);
  out.d_target_ext << -target_ext.R.transpose(), so3::hat(out.p);
  out.d_inverse_depth = -B * u / (lambda * lambda);
  return out;
}

// ∂(observation − π(p))/∂p for π(p) = (x/z, y/z).
Mat23 negativeProjectionJacobian(const Vec3& p) {
  const double iz = 1.0 / p.z();
  Mat23 J;
  J << iz, 0.0, -p.x() * iz * iz,  //
      0.0, iz, -p.y() * iz * iz;
  return -J;
}

Vec2 projectionResidual(const Vec2& observation, const Vec3& p) { return observation - p.head<2>() / p.z(); }

// A point at or behind the camera has no projection; Ceres then rejects the step (the window
// drops such features before it solves).
constexpr double kMinDepth = 1e-6;

template <int Rows, int Cols>
void setBlock(double** jacobians, int index, int row, const Eigen::Matrix<double, Rows, Cols>& block, int total_rows) {
  if (jacobians == nullptr || jacobians[index] == nullptr) return;
  // Ceres stores Jacobians row-major; a single column is the same either way.
  constexpr int kOrder = Cols == 1 ? Eigen::ColMajor : Eigen::RowMajor;
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Cols, kOrder>> J(jacobians[index], total_rows, Cols);
  J.template middleRows<Rows>(row) = block;
}

}  // namespace

Eigen::Matrix2d reprojectionSqrtInformation(const Vec2& focal, double pixel_sigma) {
  return (focal / pixel_sigma).asDiagonal();
}

StereoReprojectionFactor::StereoReprojectionFactor(const Vec2& anchor, const Vec2& left, const Vec2& right,
                                                   const Eigen::Matrix2d& sqrt_info_left,
                                                   const Eigen::Matrix2d& sqrt_info_right)
    : anchor_(anchor.homogeneous()), left_(left), right_(right), sqrt_info_left_(sqrt_info_left),
      sqrt_info_right_(sqrt_info_right) {}

bool StereoReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                        double** jacobians) const {
  const PoseBlock Ti(parameters[0]), Tj(parameters[1]), ext_l(parameters[2]), ext_r(parameters[3]);
  const double lambda = parameters[4][0];
  const TwoFramePoint L = twoFramePoint(anchor_, lambda, Ti, Tj, ext_l, ext_l);
  const TwoFramePoint R = twoFramePoint(anchor_, lambda, Ti, Tj, ext_l, ext_r);
  // A point behind a camera at the state tried gives nothing instead of failing the evaluation:
  // a failed evaluation makes the solver reject the step, and a feature near the camera plane
  // can then stall every step of the window; the outlier pass after the solve drops such a
  // feature (FeatureManager). The same in the two factors below.
  if (L.p.z() < kMinDepth || R.p.z() < kMinDepth) return zeroEvaluation(*this, residuals, jacobians);
  Eigen::Map<Eigen::Vector4d> r(residuals);
  r.head<2>() = sqrt_info_left_ * projectionResidual(left_, L.p);
  r.tail<2>() = sqrt_info_right_ * projectionResidual(right_, R.p);
  if (jacobians == nullptr) return true;
  const Mat23 GL = sqrt_info_left_ * negativeProjectionJacobian(L.p);
  const Mat23 GR = sqrt_info_right_ * negativeProjectionJacobian(R.p);
  const Eigen::Matrix<double, 2, 6> zero26 = Eigen::Matrix<double, 2, 6>::Zero();
  // The left extrinsic enters the left residual twice: as anchor and as target camera.
  const Eigen::Matrix<double, 2, 6> left_ext = GL * (L.d_anchor_ext + L.d_target_ext);
  setBlock(jacobians, 0, 0, liftPoseJacobian<2>(GL * L.d_pose_i, Ti.q), 4);
  setBlock(jacobians, 0, 2, liftPoseJacobian<2>(GR * R.d_pose_i, Ti.q), 4);
  setBlock(jacobians, 1, 0, liftPoseJacobian<2>(GL * L.d_pose_j, Tj.q), 4);
  setBlock(jacobians, 1, 2, liftPoseJacobian<2>(GR * R.d_pose_j, Tj.q), 4);
  setBlock(jacobians, 2, 0, liftPoseJacobian<2>(left_ext, ext_l.q), 4);
  setBlock(jacobians, 2, 2, liftPoseJacobian<2>(GR * R.d_anchor_ext, ext_l.q), 4);
  setBlock(jacobians, 3, 0, liftPoseJacobian<2>(zero26, ext_r.q), 4);
  setBlock(jacobians, 3, 2, liftPoseJacobian<2>(GR * R.d_target_ext, ext_r.q), 4);
  setBlock(jacobians, 4, 0, Eigen::Matrix<double, 2, 1>(GL * L.d_inverse_depth), 4);
  setBlock(jacobians, 4, 2, Eigen::Matrix<double, 2, 1>(GR * R.d_inverse_depth), 4);
  return true;
}

MonoReprojectionFactor::MonoReprojectionFactor(const Vec2& anchor, const Vec2& left,
                                               const Eigen::Matrix2d& sqrt_info_left)
    : anchor_(anchor.homogeneous()), left_(left), sqrt_info_left_(sqrt_info_left) {}

bool MonoReprojectionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const PoseBlock Ti(parameters[0]), Tj(parameters[1]), ext_l(parameters[2]);
  const double lambda = parameters[3][0];
  const TwoFramePoint L = twoFramePoint(anchor_, lambda, Ti, Tj, ext_l, ext_l);
  if (L.p.z() < kMinDepth) return zeroEvaluation(*this, residuals, jacobians);
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_left_ * projectionResidual(left_, L.p);
  if (jacobians == nullptr) return true;
  const Mat23 G = sqrt_info_left_ * negativeProjectionJacobian(L.p);
  setBlock(jacobians, 0, 0, liftPoseJacobian<2>(G * L.d_pose_i, Ti.q), 2);
  setBlock(jacobians, 1, 0, liftPoseJacobian<2>(G * L.d_pose_j, Tj.q), 2);
  setBlock(jacobians, 2, 0, liftPoseJacobian<2>(G * (L.d_anchor_ext + L.d_target_ext), ext_l.q), 2);
  setBlock(jacobians, 3, 0, Eigen::Matrix<double, 2, 1>(G * L.d_inverse_depth), 2);
  return true;
}

AnchorStereoFactor::AnchorStereoFactor(const Vec2& anchor, const Vec2& right, const Eigen::Matrix2d& sqrt_info_right)
    : anchor_(anchor.homogeneous()), right_(right), sqrt_info_right_(sqrt_info_right) {}

bool AnchorStereoFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const PoseBlock ext_l(parameters[0]), ext_r(parameters[1]);
  const double lambda = parameters[2][0];
  const Vec3 p_cl = anchor_ / lambda;
  const Vec3 p_b = ext_l.R * p_cl + ext_l.p;
  const Vec3 p_cr = ext_r.R.transpose() * (p_b - ext_r.p);
  if (p_cr.z() < kMinDepth) return zeroEvaluation(*this, residuals, jacobians);
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_right_ * projectionResidual(right_, p_cr);
  if (jacobians == nullptr) return true;
  const Mat23 G = sqrt_info_right_ * negativeProjectionJacobian(p_cr);
  const Mat3 Rrt = ext_r.R.transpose();
  Mat36 d_left, d_right;
  d_left << Rrt, -Rrt * ext_l.R * so3::hat(p_cl);
  d_right << -Rrt, so3::hat(p_cr);
  setBlock(jacobians, 0, 0, liftPoseJacobian<2>(G * d_left, ext_l.q), 2);
  setBlock(jacobians, 1, 0, liftPoseJacobian<2>(G * d_right, ext_r.q), 2);
  setBlock(jacobians, 2, 0, Eigen::Matrix<double, 2, 1>(G * (-Rrt * ext_l.R * anchor_ / (lambda * lambda))), 2);
  return true;
}

ceres::ResidualBlockId addVisualObservation(ceres::Problem& problem, const Vec2& anchor,
                                            const StereoObservation& observation, bool in_anchor_frame,
                                            double* pose_i, double* pose_j, double* T_b_cl, double* T_b_cr,
                                            double* inverse_depth, const VisualFactorOptions& options) {
  const Eigen::Matrix2d info_l = reprojectionSqrtInformation(options.left_focal, options.pixel_sigma);
  const Eigen::Matrix2d info_r = reprojectionSqrtInformation(options.right_focal, options.pixel_sigma);
  auto loss = std::make_unique<ceres::HuberLoss>(options.huber_delta);
  if (in_anchor_frame) {
    if (!observation.right) return nullptr;
    return problem.AddResidualBlock(new AnchorStereoFactor(anchor, *observation.right, info_r), loss.release(),
                                    T_b_cl, T_b_cr, inverse_depth);
  }
  if (observation.right) {
    return problem.AddResidualBlock(
        new StereoReprojectionFactor(anchor, observation.left, *observation.right, info_l, info_r), loss.release(),
        pose_i, pose_j, T_b_cl, T_b_cr, inverse_depth);
  }
  return problem.AddResidualBlock(new MonoReprojectionFactor(anchor, observation.left, info_l), loss.release(),
                                  pose_i, pose_j, T_b_cl, inverse_depth);
}

}  // namespace lviq
