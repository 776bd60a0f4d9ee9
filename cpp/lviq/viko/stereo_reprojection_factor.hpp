#pragma once
// The visual factor r_c = [r_cl, r_cr] of eq. 14 with inverse-depth features: feature m is
// anchored in the left camera of the first frame i that saw it, at P_cl,i = u_i / λ with u_i
// its undistorted observation (x, y, 1) there. Its point in camera c of frame j is
//   P_c,j = R_bcᵀ (R_jᵀ (R_i (R_bl P_cl,i + t_bl) + p_i − p_j) − t_bc),
// and each residual is sqrt_info · (observation − π(P)) with π the pinhole projection on the
// z = 1 plane (observations are undistorted by the camera model before they get here).
// Parameter blocks: body poses T_w_b (7: p, q xyzw), the extrinsics T_b_cl and T_b_cr of eq. 1
// (7 each), all on PoseManifold; the inverse depth λ (1). Jacobians are analytic.
// With the stereo pair held rigid (`VikoConfig::estimate_stereo_extrinsic` off) the right camera
// is T_b_cr = T_b_cl·T_cl_cr with T_cl_cr the calibration's, and the Rigid* factors below take the
// left extrinsic alone: one camera block fewer on every feature, which is what the window's Schur
// elimination pays for per feature (docs/viko.md "The stereo pair held rigid").
#include <ceres/ceres.h>

#include <optional>

#include "lviq/math/se3.hpp"
#include "lviq/viko/pose_manifold.hpp"

namespace lviq {

using Vec2 = Eigen::Vector2d;

/// Frame j ≠ anchor i, both cameras: residual (r_cl, r_cr), 4. Blocks: pose_i, pose_j,
/// T_b_cl, T_b_cr, λ.
class StereoReprojectionFactor final : public ceres::SizedCostFunction<4, 7, 7, 7, 7, 1> {
 public:
  StereoReprojectionFactor(const Vec2& anchor, const Vec2& left, const Vec2& right,
                           const Eigen::Matrix2d& sqrt_info_left, const Eigen::Matrix2d& sqrt_info_right);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Vec3 anchor_;
  Vec2 left_, right_;
  Eigen::Matrix2d sqrt_info_left_, sqrt_info_right_;
};

/// Frame j ≠ anchor i, left camera only (no stereo match): r_cl, 2. Blocks: pose_i, pose_j,
/// T_b_cl, λ.
class MonoReprojectionFactor final : public ceres::SizedCostFunction<2, 7, 7, 7, 1> {
 public:
  MonoReprojectionFactor(const Vec2& anchor, const Vec2& left, const Eigen::Matrix2d& sqrt_info_left);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Vec3 anchor_;
  Vec2 left_;
  Eigen::Matrix2d sqrt_info_left_;
};

/// The anchor frame's own right observation: r_cr, 2 (its r_cl vanishes by construction).
/// Blocks: T_b_cl, T_b_cr, λ.
class AnchorStereoFactor final : public ceres::SizedCostFunction<2, 7, 7, 1> {
 public:
  AnchorStereoFactor(const Vec2& anchor, const Vec2& right, const Eigen::Matrix2d& sqrt_info_right);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Vec3 anchor_;
  Vec2 right_;
  Eigen::Matrix2d sqrt_info_right_;
};

/// StereoReprojectionFactor with T_b_cr = T_b_cl·T_cl_cr, T_cl_cr fixed: residual (r_cl, r_cr), 4.
/// Blocks: pose_i, pose_j, T_b_cl, λ.
class RigidStereoReprojectionFactor final : public ceres::SizedCostFunction<4, 7, 7, 7, 1> {
 public:
  RigidStereoReprojectionFactor(const Vec2& anchor, const Vec2& left, const Vec2& right,
                                const Eigen::Matrix2d& sqrt_info_left, const Eigen::Matrix2d& sqrt_info_right,
                                const Pose& T_cl_cr);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Vec3 anchor_;
  Vec2 left_, right_;
  Eigen::Matrix2d sqrt_info_left_, sqrt_info_right_;
  Pose T_cl_cr_;
};

/// AnchorStereoFactor with the pair rigid: the anchor's right observation depends on λ alone.
/// Residual r_cr, 2. Block: λ.
class RigidAnchorStereoFactor final : public ceres::SizedCostFunction<2, 1> {
 public:
  RigidAnchorStereoFactor(const Vec2& anchor, const Vec2& right, const Eigen::Matrix2d& sqrt_info_right,
                          const Pose& T_cl_cr);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Vec3 anchor_;
  Vec2 right_;
  Eigen::Matrix2d sqrt_info_right_;
  Pose T_cl_cr_;
};

/// ∂(T_b_cr tangent)/∂(T_b_cl tangent) for T_b_cr = T_b_cl·T_cl_cr with T_cl_cr fixed, on the
/// tangents (δt, δθ) of PoseManifold: [[I, −R_b_cl [t_cl_cr]×], [0, R_cl_crᵀ]].
Mat6 rigidRightExtrinsicJacobian(const Mat3& R_b_cl, const Pose& T_cl_cr);

struct VisualFactorOptions {
  double pixel_sigma = 1.5;  ///< px, observation noise
  double huber_delta = 1.0;  ///< Huber threshold ρ of eq. 13, on the whitened residual (sigmas)
  Vec2 left_focal{460.0, 460.0};   ///< (fx, fy) of the left camera: pixels per normalized unit
  Vec2 right_focal{460.0, 460.0};
};

/// sqrt_info for one camera: diag(fx, fy) / pixel_sigma (residuals in sigmas).
Eigen::Matrix2d reprojectionSqrtInformation(const Vec2& focal, double pixel_sigma);

/// One observation of a feature in some frame (undistorted normalized coordinates).
struct StereoObservation {
  Vec2 left;
  std::optional<Vec2> right;
};

/// Adds the factor that fits the observation, with a Huber loss: in the anchor frame the
/// AnchorStereoFactor (nothing without a right match), elsewhere the stereo or the mono
/// factor. pose_j is ignored when in_anchor_frame. Returns nullptr when nothing was added.
ceres::ResidualBlockId addVisualObservation(ceres::Problem& problem, const Vec2& anchor,
                                            const StereoObservation& observation, bool in_anchor_frame,
                                            double* pose_i, double* pose_j, double* T_b_cl, double* T_b_cr,
                                            double* inverse_depth, const VisualFactorOptions& options = {});

}  // namespace lviq
