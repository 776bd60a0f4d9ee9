#pragma once
// The visual factor r_c = [r_cl, r_cr] of eq. 14 with inverse-depth features, on the window's
// camera-frame poses: feature m is anchored in the left camera of the first frame i that saw
// it, at P_cl,i = u_i / λ with u_i its undistorted observation (x, y, 1) there. Its point in
// the left camera of frame j and in that frame's right camera are
//   P_cl,j = R_jᵀ (R_i P_cl,i + p_i − p_j),   P_cr,j = R_lrᵀ (P_cl,j − t_lr),
// with T_w_cl (R, p) the left camera's pose of each frame and T_cl_cr the stereo extrinsic, and
// each residual is sqrt_info · (observation − π(P)) with π the pinhole projection on the z = 1
// plane (observations are undistorted by the camera model before they get here).
// The body poses and the IMU-camera extrinsic T_b_cl of eq. 1 are the same state written
// T_w_b = T_w_cl·T_b_cl⁻¹ (the IMU and leg factors see them so, composed_pose_factor.hpp), so the
// estimated T_b_cl is in no visual residual: a left observation ties two frames and λ, a right
// one T_cl_cr besides (docs/viko_time.md "The window in the camera's frame").
// Parameter blocks: poses T_w_cl and T_cl_cr (7: p, q xyzw) on PoseManifold, λ (1). Jacobians
// are analytic.
#include <ceres/ceres.h>

#include <optional>

#include "lviq/math/se3.hpp"
#include "lviq/viko/pose_manifold.hpp"

namespace lviq {

using Vec2 = Eigen::Vector2d;

/// Frame j ≠ anchor i, both cameras: residual (r_cl, r_cr), 4. Blocks: T_w_cl of i and of j,
/// T_cl_cr, λ.
class StereoReprojectionFactor final : public ceres::SizedCostFunction<4, 7, 7, 7, 1> {
 public:
  StereoReprojectionFactor(const Vec2& anchor, const Vec2& left, const Vec2& right,
                           const Eigen::Matrix2d& sqrt_info_left, const Eigen::Matrix2d& sqrt_info_right);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Vec3 anchor_;
  Vec2 left_, right_;
  Eigen::Matrix2d sqrt_info_left_, sqrt_info_right_;
};

/// Frame j ≠ anchor i, left camera only (no stereo match): r_cl, 2. Blocks: T_w_cl of i and of
/// j, λ.
class MonoReprojectionFactor final : public ceres::SizedCostFunction<2, 7, 7, 1> {
 public:
  MonoReprojectionFactor(const Vec2& anchor, const Vec2& left, const Eigen::Matrix2d& sqrt_info_left);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Vec3 anchor_;
  Vec2 left_;
  Eigen::Matrix2d sqrt_info_left_;
};

/// The anchor frame's own right observation: r_cr, 2 (its r_cl vanishes by construction).
/// Blocks: T_cl_cr, λ.
class AnchorStereoFactor final : public ceres::SizedCostFunction<2, 7, 1> {
 public:
  AnchorStereoFactor(const Vec2& anchor, const Vec2& right, const Eigen::Matrix2d& sqrt_info_right);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Vec3 anchor_;
  Vec2 right_;
  Eigen::Matrix2d sqrt_info_right_;
};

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
                                            double* pose_i, double* pose_j, double* T_cl_cr, double* inverse_depth, const VisualFactorOptions& options = {});

}  // namespace lviq
