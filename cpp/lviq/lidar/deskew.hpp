#pragma once
// Motion compensation of a scan (paper eq. 7): every point, measured at its own time t_p,
// is moved into the body (IMU) frame at the scan end t_e with the IMU-propagated poses,
//   P^b_e = R_eᵀ ( R_p (R_bL P^L + p_bL) + p_p − p_e ),
// where (R_p, p_p) is the body pose at t_p and (R_bL, p_bL) = T_imu_lidar.
// The paper writes the rotation of the last IMU sample as R̂_i and the world point as
// R̂_{k+1} P^b_e + p̂_{k+1}; that last step belongs to the filter, which owns R̂_{k+1}.
#include <vector>

#include "lviq/imu/imu_propagator.hpp"
#include "lviq/lidar/point_cloud.hpp"
#include "lviq/math/se3.hpp"

namespace lviq {

/// One sample of the body trajectory: the IMU propagator's record (imu_propagator.hpp) with
/// a flag for poses that come without rates. With `has_rates` the pose inside the interval
/// that starts here follows the IMU kinematics of the record, poseAt() (as FAST-LIO2 does):
///   R(t) = R·Exp(ω_b·dt),  p(t) = p + v·dt + ½·a·dt².
/// Without rates (e.g. ground-truth poses) it is interpolated between neighbouring samples
/// (slerp on SO(3), linear in position).
struct TimedPose : PropagatedPose {
  bool has_rates = false;
};

/// Poses looked up at arbitrary times from time-ordered samples.
class PoseTimeline {
 public:
  /// Throws std::invalid_argument on an empty list or on times that are not increasing.
  explicit PoseTimeline(std::vector<TimedPose> samples);
  /// The body pose T_world_body at time t. Outside [front.t, back.t] the boundary sample is
  /// extrapolated with its rates (held constant without them); `covers` tells which case.
  Pose at(double t) const;
  bool covers(double t) const { return t >= samples_.front().t && t <= samples_.back().t; }
  const std::vector<TimedPose>& samples() const { return samples_; }

 private:
  std::vector<TimedPose> samples_;
};

enum class DeskewFrame { kImu, kLidar };

struct DeskewResult {
  PointCloud cloud;               ///< the points at the scan end, in the requested frame
  std::size_t extrapolated = 0;   ///< points whose time lies outside the pose timeline
};

/// Deskews every point of `cloud` (LiDAR frame) to `scan_end` (on the pose clock).
/// The output keeps the stamp, time offsets and intensities of the input (a later step may
/// still read them); its points are in the body or LiDAR frame at `scan_end`.
/// The cloud is taken by value: pass an rvalue to have its points transformed in place.
DeskewResult deskewToScanEnd(PointCloud cloud, const PoseTimeline& poses, const Pose& T_imu_lidar,
                             double scan_end, DeskewFrame frame = DeskewFrame::kImu);

/// The latest point time of a cloud (its stamp when it has no time offsets).
double scanEndTime(const PointCloud& cloud);

}  // namespace lviq
