#pragma once
// The measurement noise of one LiDAR return (the model of VoxelMap, Yuan et al., RA-L 2022):
// a range error σ_r along the beam and a bearing error σ_b (radians) across it, so the
// covariance in the sensor frame is  Σ = σ_r²·d·dᵀ + (r·σ_b)²·(I − d·dᵀ),  d = p/‖p‖, r = ‖p‖.
#include "lviq/math/so3.hpp"

namespace lviq {

struct LidarNoise {
  double range_sigma = 0.02;      ///< [m]
  double bearing_sigma = 0.0017;  ///< [rad] (0.1°)
};

/// Covariance of a point measured at `p_sensor` (LiDAR frame, origin at the sensor).
Mat3 rangeBearingCovariance(const Vec3& p_sensor, const LidarNoise& noise);

/// Covariance of the world point R·p + t when p has covariance `cov_p` and the pose
/// (R ⊞ δθ, t + δt) has covariances `cov_rot`, `cov_pos` (uncorrelated):
///   Σ_w = R Σ_p Rᵀ + R [p]× Σ_θ [p]×ᵀ Rᵀ + Σ_t.
Mat3 worldPointCovariance(const Mat3& R, const Vec3& p, const Mat3& cov_p, const Mat3& cov_rot = Mat3::Zero(),
                          const Mat3& cov_pos = Mat3::Zero());

/// The pose part of that covariance alone, R [p]× Σ_θ [p]×ᵀ Rᵀ + Σ_t (for a caller that needs
/// the point's own part and the pose's apart).
Mat3 poseUncertaintyCovariance(const Mat3& R, const Vec3& p, const Mat3& cov_rot, const Mat3& cov_pos);

}  // namespace lviq
