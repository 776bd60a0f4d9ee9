#include "lviq/viko/stereo_reprojection_factor.hpp"

#include <memory>

#include "lviq/viko/zero_evaluation.hpp"

namespace lviq {
namespace {

using Mat23 = Eigen::Matrix<double, 2, 3>;
using Mat26 = Eigen::Matrix<double, 2, 6>;

// The chain of eq. 14 from the anchor bearing to the left camera of frame j, shared by both
// cameras of j: the point P_cl,j and its derivatives w.r.t. the tangents it depends on, columns
// T_w_cl of i (6), of j (6), λ (1). The right camera then only adds P_cr = R_lrᵀ (P_cl − t_lr).
struct LeftPoint {
  Vec3 p;
  Eigen::Matrix<double, 3, 13> d;
};

LeftPoint leftPoint(const Vec3& u, double lambda, const PoseBlock& Ti, const PoseBlock& Tj) {
  const Vec3 p_ci = u / lambda;
  const Mat3 Q = Tj.R.transpose();  // world -> left camera j
  LeftPoint out;
  out.p = Q * (Ti.R * p_ci + Ti.p - Tj.p);
  const Mat3 P = Q * Ti.R;  // left camera i -> left camera j
  out.d << Q, -P * so3::hat(p_ci), -Q, so3::hat(out.p), -P * u / (lambda * lambda);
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

// The right camera's view of a left-camera point: the point, the whitened residual, and (with
// `jacobians`) ∂r/∂P_cl (2 x 3) and ∂r/∂T_cl_cr (2 x 6).
struct RightResidual {
  bool in_front = false;
  Vec2 r;
  Mat23 d_left_point;
  Mat26 d_stereo_ext;
};

RightResidual rightResidual(const Vec3& p_cl, const PoseBlock& T_lr, const Vec2& observation,
                            const Eigen::Matrix2d& sqrt_info, bool jacobians) {
  RightResidual out;
  const Mat3 Rt = T_lr.R.transpose();
  const Vec3 p = Rt * (p_cl - T_lr.p);
  if (p.z() < kMinDepth) return out;
  out.in_front = true;
  out.r = sqrt_info * projectionResidual(observation, p);
  if (!jacobians) return out;
  const Mat23 G = sqrt_info * negativeProjectionJacobian(p);
  out.d_left_point = G * Rt;
  out.d_stereo_ext << -out.d_left_point, G * so3::hat(p);
  return out;
}

// Ceres stores Jacobians row-major; a pose block's tangent columns are lifted to its 7 numbers.
template <int Rows>
void setPoseBlock(double** jacobians, int index, const Eigen::Matrix<double, Rows, 6>& tangent, const Quat& q) {
  if (jacobians[index] == nullptr) return;
  Eigen::Map<Eigen::Matrix<double, Rows, 7, Eigen::RowMajor>> J(jacobians[index]);
  J = liftPoseJacobian<Rows>(tangent, q);
}

template <int Rows>
void setInverseDepthBlock(double** jacobians, int index, const Eigen::Matrix<double, Rows, 1>& column) {
  if (jacobians[index] == nullptr) return;
  Eigen::Map<Eigen::Matrix<double, Rows, 1>> J(jacobians[index]);
  J = column;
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
  const PoseBlock Ti(parameters[0]), Tj(parameters[1]), T_lr(parameters[2]);
  const double lambda = parameters[3][0];
  const bool with_jacobians = jacobians != nullptr;
  const LeftPoint L = leftPoint(anchor_, lambda, Ti, Tj);
  const RightResidual R = rightResidual(L.p, T_lr, right_, sqrt_info_right_, with_jacobians);
  // A point behind a camera at the state tried gives nothing instead of failing the evaluation:
  // a failed evaluation makes the solver reject the step, and a feature near the camera plane
  // can then stall every step of the window; the outlier pass after the solve drops such a
  // feature (FeatureManager). The same in the factors below.
  if (L.p.z() < kMinDepth || !R.in_front) return zeroEvaluation(*this, residuals, jacobians);
  Eigen::Map<Eigen::Vector4d> r(residuals);
  r << sqrt_info_left_ * projectionResidual(left_, L.p), R.r;
  if (!with_jacobians) return true;
  Eigen::Matrix<double, 4, 13> chain;
  chain << sqrt_info_left_ * negativeProjectionJacobian(L.p) * L.d, R.d_left_point * L.d;
  setPoseBlock<4>(jacobians, 0, chain.middleCols<6>(0), Ti.q);
  setPoseBlock<4>(jacobians, 1, chain.middleCols<6>(6), Tj.q);
  Eigen::Matrix<double, 4, 6> stereo_ext;
  stereo_ext << Mat26::Zero(), R.d_stereo_ext;  // the left residual does not see the right camera
  setPoseBlock<4>(jacobians, 2, stereo_ext, T_lr.q);
  setInverseDepthBlock<4>(jacobians, 3, chain.col(12));
  return true;
}

MonoReprojectionFactor::MonoReprojectionFactor(const Vec2& anchor, const Vec2& left,
                                               const Eigen::Matrix2d& sqrt_info_left)
    : anchor_(anchor.homogeneous()), left_(left), sqrt_info_left_(sqrt_info_left) {}

bool MonoReprojectionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const PoseBlock Ti(parameters[0]), Tj(parameters[1]);
  const double lambda = parameters[2][0];
  const LeftPoint L = leftPoint(anchor_, lambda, Ti, Tj);
  if (L.p.z() < kMinDepth) return zeroEvaluation(*this, residuals, jacobians);
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_left_ * projectionResidual(left_, L.p);
  if (jacobians == nullptr) return true;
  const Eigen::Matrix<double, 2, 13> chain = sqrt_info_left_ * negativeProjectionJacobian(L.p) * L.d;
  setPoseBlock<2>(jacobians, 0, chain.middleCols<6>(0), Ti.q);
  setPoseBlock<2>(jacobians, 1, chain.middleCols<6>(6), Tj.q);
  setInverseDepthBlock<2>(jacobians, 2, chain.col(12));
  return true;
}

AnchorStereoFactor::AnchorStereoFactor(const Vec2& anchor, const Vec2& right, const Eigen::Matrix2d& sqrt_info_right)
    : anchor_(anchor.homogeneous()), right_(right), sqrt_info_right_(sqrt_info_right) {}

bool AnchorStereoFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const PoseBlock T_lr(parameters[0]);
  const double lambda = parameters[1][0];
  const RightResidual R = rightResidual(anchor_ / lambda, T_lr, right_, sqrt_info_right_, jacobians != nullptr);
  if (!R.in_front) return zeroEvaluation(*this, residuals, jacobians);
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = R.r;
  if (jacobians == nullptr) return true;
  setPoseBlock<2>(jacobians, 0, R.d_stereo_ext, T_lr.q);
  setInverseDepthBlock<2>(jacobians, 1, Eigen::Vector2d(R.d_left_point * (-anchor_ / (lambda * lambda))));
  return true;
}

ceres::ResidualBlockId addVisualObservation(ceres::Problem& problem, const Vec2& anchor,
                                            const StereoObservation& observation, bool in_anchor_frame,
                                            double* pose_i, double* pose_j, double* T_cl_cr, double* inverse_depth,
                                            const VisualFactorOptions& options) {
  const Eigen::Matrix2d info_l = reprojectionSqrtInformation(options.left_focal, options.pixel_sigma);
  const Eigen::Matrix2d info_r = reprojectionSqrtInformation(options.right_focal, options.pixel_sigma);
  auto loss = std::make_unique<ceres::HuberLoss>(options.huber_delta);
  if (in_anchor_frame) {
    if (!observation.right) return nullptr;
    return problem.AddResidualBlock(new AnchorStereoFactor(anchor, *observation.right, info_r), loss.release(),
                                    T_cl_cr, inverse_depth);
  }
  if (observation.right) {
    return problem.AddResidualBlock(
        new StereoReprojectionFactor(anchor, observation.left, *observation.right, info_l, info_r), loss.release(),
        pose_i, pose_j, T_cl_cr, inverse_depth);
  }
  return problem.AddResidualBlock(new MonoReprojectionFactor(anchor, observation.left, info_l), loss.release(),
                                  pose_i, pose_j, inverse_depth);
}

}  // namespace lviq
