#include "lviq/viko/stereo_reprojection_factor.hpp"

#include <memory>

#include "lviq/viko/zero_evaluation.hpp"

namespace lviq {
namespace {

using Mat36 = Eigen::Matrix<double, 3, 6>;
using Mat23 = Eigen::Matrix<double, 2, 3>;
using Mat26 = Eigen::Matrix<double, 2, 6>;

// The chain of eq. 14 from the anchor bearing to body frame j, shared by both cameras of j:
// the point p_bj and its derivatives w.r.t. the tangents it depends on, columns pose_i (6),
// pose_j (6), anchor extrinsic (6), λ (1). A target camera t then only adds
// P_t = R_tᵀ (p_bj − t_t), whose derivative w.r.t. p_bj is R_tᵀ.
struct BodyPoint {
  Vec3 p_bj;
  Eigen::Matrix<double, 3, 19> d;
};

BodyPoint bodyPoint(const Vec3& u, double lambda, const PoseBlock& Ti, const PoseBlock& Tj, const PoseBlock& anchor_ext) {
  const Vec3 p_ca = u / lambda;
  const Vec3 p_bi = anchor_ext.R * p_ca + anchor_ext.p;
  const Vec3 p_w = Ti.R * p_bi + Ti.p;
  const Mat3 Q = Tj.R.transpose();  // world -> body j
  BodyPoint out;
  out.p_bj = Q * (p_w - Tj.p);
  const Mat3 P = Q * Ti.R;          // body i -> body j
  const Mat3 S = P * anchor_ext.R;  // anchor camera -> body j
  out.d << Q, -P * so3::hat(p_bi), -Q, so3::hat(out.p_bj), P, -S * so3::hat(p_ca), -S * u / (lambda * lambda);
  return out;
}

// A point in target camera t (extrinsic T_b_ct) of frame j: its whitened projection residual,
// ∂r/∂(pose_i, pose_j, anchor extrinsic, λ) (2 x 19) and ∂r/∂(target extrinsic) (2 x 6).
struct CameraResidual {
  bool in_front = false;
  Vec2 r;
  Eigen::Matrix<double, 2, 19> d_chain;
  Mat26 d_target_ext;
};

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

CameraResidual cameraResidual(const BodyPoint& b, const PoseBlock& target_ext, const Vec2& observation,
                              const Eigen::Matrix2d& sqrt_info, bool with_jacobians) {
  CameraResidual out;
  const Mat3 Rt_t = target_ext.R.transpose();
  const Vec3 p = Rt_t * (b.p_bj - target_ext.p);
  if (p.z() < kMinDepth) return out;
  out.in_front = true;
  out.r = sqrt_info * projectionResidual(observation, p);
  if (!with_jacobians) return out;
  const Mat23 G = sqrt_info * negativeProjectionJacobian(p);
  const Mat23 K = G * Rt_t;
  out.d_chain.noalias() = K * b.d;
  out.d_target_ext << -K, G * so3::hat(p);
  return out;
}

template <int Rows, int Cols>
void setBlock(double** jacobians, int index, int row, const Eigen::Matrix<double, Rows, Cols>& block, int total_rows) {
  if (jacobians == nullptr || jacobians[index] == nullptr) return;
  // Ceres stores Jacobians row-major; a single column is the same either way.
  constexpr int kOrder = Cols == 1 ? Eigen::ColMajor : Eigen::RowMajor;
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Cols, kOrder>> J(jacobians[index], total_rows, Cols);
  J.template middleRows<Rows>(row) = block;
}

// Both cameras of frame j, for the stereo factors: (r_cl, r_cr) and, with Jacobians, the 4 x 19
// chain on (pose_i, pose_j, left extrinsic as anchor and as left target, λ) and ∂r_cr/∂(right
// target extrinsic), 2 x 6.
struct StereoResidual {
  bool in_front = false;
  Eigen::Vector4d r;
  Eigen::Matrix<double, 4, 19> chain;
  Mat26 d_right_ext;
};

StereoResidual stereoResidual(const Vec3& anchor, double lambda, const PoseBlock& Ti, const PoseBlock& Tj,
                              const PoseBlock& ext_l, const PoseBlock& ext_r, const Vec2& left, const Vec2& right,
                              const Eigen::Matrix2d& sqrt_info_left, const Eigen::Matrix2d& sqrt_info_right,
                              bool with_jacobians) {
  StereoResidual out;
  const BodyPoint b = bodyPoint(anchor, lambda, Ti, Tj, ext_l);
  const CameraResidual L = cameraResidual(b, ext_l, left, sqrt_info_left, with_jacobians);
  const CameraResidual R = cameraResidual(b, ext_r, right, sqrt_info_right, with_jacobians);
  if (!L.in_front || !R.in_front) return out;
  out.in_front = true;
  out.r << L.r, R.r;
  if (!with_jacobians) return out;
  out.chain << L.d_chain, R.d_chain;
  // The left extrinsic enters the left residual twice: as anchor and as target camera.
  out.chain.block<2, 6>(0, 12) += L.d_target_ext;
  out.d_right_ext = R.d_target_ext;
  return out;
}

// The chain's pose_i, pose_j and left-extrinsic columns lifted into blocks 0-2, its λ column into
// block `lambda_block`.
void setStereoJacobians(double** jacobians, const Eigen::Matrix<double, 4, 19>& chain, const PoseBlock& Ti,
                        const PoseBlock& Tj, const PoseBlock& ext_l, int lambda_block) {
  auto lift = [&](int index, const Eigen::Matrix<double, 4, 6>& tangent, const Quat& q) {
    if (jacobians[index] == nullptr) return;
    Eigen::Map<Eigen::Matrix<double, 4, 7, Eigen::RowMajor>> J(jacobians[index]);
    J = liftPoseJacobian<4>(tangent, q);
  };
  lift(0, chain.middleCols<6>(0), Ti.q);
  lift(1, chain.middleCols<6>(6), Tj.q);
  lift(2, chain.middleCols<6>(12), ext_l.q);
  if (jacobians[lambda_block] != nullptr) {
    Eigen::Map<Eigen::Vector4d> J(jacobians[lambda_block]);
    J = chain.col(18);
  }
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
  const StereoResidual s = stereoResidual(anchor_, lambda, Ti, Tj, ext_l, ext_r, left_, right_, sqrt_info_left_,
                                          sqrt_info_right_, jacobians != nullptr);
  // A point behind a camera at the state tried gives nothing instead of failing the evaluation:
  // a failed evaluation makes the solver reject the step, and a feature near the camera plane
  // can then stall every step of the window; the outlier pass after the solve drops such a
  // feature (FeatureManager). The same in the factors below.
  if (!s.in_front) return zeroEvaluation(*this, residuals, jacobians);
  Eigen::Map<Eigen::Vector4d> r(residuals);
  r = s.r;
  if (jacobians == nullptr) return true;
  setStereoJacobians(jacobians, s.chain, Ti, Tj, ext_l, 4);
  if (jacobians[3] != nullptr) {
    Eigen::Matrix<double, 4, 6> right_ext;
    right_ext << Mat26::Zero(), s.d_right_ext;
    Eigen::Map<Eigen::Matrix<double, 4, 7, Eigen::RowMajor>> J(jacobians[3]);
    J = liftPoseJacobian<4>(right_ext, ext_r.q);
  }
  return true;
}

MonoReprojectionFactor::MonoReprojectionFactor(const Vec2& anchor, const Vec2& left,
                                               const Eigen::Matrix2d& sqrt_info_left)
    : anchor_(anchor.homogeneous()), left_(left), sqrt_info_left_(sqrt_info_left) {}

bool MonoReprojectionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const PoseBlock Ti(parameters[0]), Tj(parameters[1]), ext_l(parameters[2]);
  const double lambda = parameters[3][0];
  const bool with_jacobians = jacobians != nullptr;
  const CameraResidual L =
      cameraResidual(bodyPoint(anchor_, lambda, Ti, Tj, ext_l), ext_l, left_, sqrt_info_left_, with_jacobians);
  if (!L.in_front) return zeroEvaluation(*this, residuals, jacobians);
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = L.r;
  if (!with_jacobians) return true;
  setBlock(jacobians, 0, 0, liftPoseJacobian<2>(L.d_chain.middleCols<6>(0), Ti.q), 2);
  setBlock(jacobians, 1, 0, liftPoseJacobian<2>(L.d_chain.middleCols<6>(6), Tj.q), 2);
  setBlock(jacobians, 2, 0, liftPoseJacobian<2>(Mat26(L.d_chain.middleCols<6>(12) + L.d_target_ext), ext_l.q), 2);
  setBlock(jacobians, 3, 0, Eigen::Matrix<double, 2, 1>(L.d_chain.col(18)), 2);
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

Mat6 rigidRightExtrinsicJacobian(const Mat3& R_b_cl, const Pose& T_cl_cr) {
  // R_b_cl Exp(δθ) R_cl_cr = R_b_cr Exp(R_cl_crᵀ δθ); t_b_cl + δt + R_b_cl Exp(δθ) t_cl_cr moves by
  // δt − R_b_cl [t_cl_cr]× δθ.
  Mat6 J = Mat6::Zero();
  J.topLeftCorner<3, 3>() = Mat3::Identity();
  J.topRightCorner<3, 3>() = -R_b_cl * so3::hat(T_cl_cr.t);
  J.bottomRightCorner<3, 3>() = T_cl_cr.R.transpose();
  return J;
}

RigidStereoReprojectionFactor::RigidStereoReprojectionFactor(const Vec2& anchor, const Vec2& left, const Vec2& right,
                                                             const Eigen::Matrix2d& sqrt_info_left,
                                                             const Eigen::Matrix2d& sqrt_info_right,
                                                             const Pose& T_cl_cr)
    : anchor_(anchor.homogeneous()), left_(left), right_(right), sqrt_info_left_(sqrt_info_left),
      sqrt_info_right_(sqrt_info_right), T_cl_cr_(T_cl_cr) {}

bool RigidStereoReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                             double** jacobians) const {
  const PoseBlock Ti(parameters[0]), Tj(parameters[1]), ext_l(parameters[2]);
  const double lambda = parameters[3][0];
  // The right camera's block as the rig puts it; only its values are read from it.
  const Pose T_b_cr = Pose(ext_l.R, ext_l.p) * T_cl_cr_;
  double right[7];
  storePose(T_b_cr.t, T_b_cr.R, right);
  const PoseBlock ext_r(right);
  StereoResidual s = stereoResidual(anchor_, lambda, Ti, Tj, ext_l, ext_r, left_, right_, sqrt_info_left_,
                                    sqrt_info_right_, jacobians != nullptr);
  if (!s.in_front) return zeroEvaluation(*this, residuals, jacobians);  // as StereoReprojectionFactor
  Eigen::Map<Eigen::Vector4d> r(residuals);
  r = s.r;
  if (jacobians == nullptr) return true;
  // Through the rig the left extrinsic is the right target camera too.
  s.chain.block<2, 6>(2, 12) += s.d_right_ext * rigidRightExtrinsicJacobian(ext_l.R, T_cl_cr_);
  setStereoJacobians(jacobians, s.chain, Ti, Tj, ext_l, 3);
  return true;
}

RigidAnchorStereoFactor::RigidAnchorStereoFactor(const Vec2& anchor, const Vec2& right,
                                                 const Eigen::Matrix2d& sqrt_info_right, const Pose& T_cl_cr)
    : anchor_(anchor.homogeneous()), right_(right), sqrt_info_right_(sqrt_info_right), T_cl_cr_(T_cl_cr) {}

bool RigidAnchorStereoFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double lambda = parameters[0][0];
  const Mat3 Rt = T_cl_cr_.R.transpose();
  const Vec3 p_cr = Rt * (anchor_ / lambda - T_cl_cr_.t);
  if (p_cr.z() < kMinDepth) return zeroEvaluation(*this, residuals, jacobians);
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_right_ * projectionResidual(right_, p_cr);
  if (jacobians == nullptr) return true;
  const Mat23 G = sqrt_info_right_ * negativeProjectionJacobian(p_cr);
  setBlock(jacobians, 0, 0, Eigen::Matrix<double, 2, 1>(G * (-Rt * anchor_ / (lambda * lambda))), 2);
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
