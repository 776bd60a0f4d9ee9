#pragma once
// LIKO, the LiDAR-inertial-kinematic odometry module (paper Sec. III-C-1, eq. 5): an iterated
// error-state Kalman update of the propagated prior at a scan end with
//   * the point-to-plane residuals of eq. 8 against the VoxelMap, re-associated at every
//     iterate, each weighted by its variance (point range-bearing noise + plane covariance);
//   * the leg velocity residuals of leg_velocity.hpp (mode liko; none in mode lio);
//   * the prior term through State::boxminusJacobian (iterated_update.hpp).
// The scan is the deskewed (eq. 7), downsampled one, in the IMU frame at the scan end.
#include <vector>

#include "lviq/liko/iterated_update.hpp"
#include "lviq/liko/leg_velocity.hpp"
#include "lviq/liko/liko_config.hpp"
#include "lviq/voxelmap/voxel_map.hpp"

namespace lviq {

struct LegHealth {
  int leg = 0;
  double residual_norm = 0.0;  ///< ‖r‖ at the prior [m/s]
  double mahalanobis2 = 0.0;   ///< innovation d² at the prior
  double weight = 0.0;         ///< Cauchy weight applied (0 when gated out)
  bool used = false;
};

struct LikoResult {
  State state;
  StateCovariance covariance = StateCovariance::Zero();
  int iterations = 0;
  bool converged = false;
  int scan_points = 0;
  int update_points = 0;       ///< of those, the ones the update matched (LikoConfig::max_points)
  int matched_points = 0;      ///< at the last iterate
  bool lidar_used = false;     ///< at least min_matches matched
  /// Eigenvalues (ascending) of the LiDAR position information H_pᵀR⁻¹H_p [1/m²]; the
  /// smallest and its eigenvector are the degeneracy measure (a corridor: its axis).
  Vec3 position_information = Vec3::Zero();
  Vec3 degenerate_direction = Vec3::Zero();
  int degenerate_dims = 0;     ///< position directions whose LiDAR information was dropped
  std::vector<LegHealth> legs;
  double degeneracy() const { return position_information.x(); }
};

class Liko {
 public:
  /// Throws std::invalid_argument on a bad config.
  explicit Liko(LikoConfig config);
  /// The update of eq. 5 at the prior (x̂, P). `map` may be null or empty (then only legs).
  /// Uses at most config.max_points of `points_imu` (evenly spread).
  LikoResult update(const State& prior, const StateCovariance& P, const std::vector<Vec3>& points_imu,
                    const VoxelMap* map, const std::vector<LegVelocityMeasurement>& legs) const;
  /// Inserts the scan at state x; point covariances include the pose uncertainty of P.
  void insertIntoMap(VoxelMap& map, const std::vector<Vec3>& points_imu, const State& x,
                     const StateCovariance& P) const;
  const LikoConfig& config() const { return config_; }

 private:
  LikoConfig config_;
};

}  // namespace lviq
