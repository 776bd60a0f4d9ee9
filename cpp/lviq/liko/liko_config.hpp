#pragma once
// Settings of the LIKO update (paper eq. 5): the iterated error-state Kalman filter over the
// point-to-plane residuals of eq. 8 and the leg velocity residuals (docs/liko.md).
#include "lviq/legs/foot_velocity.hpp"
#include "lviq/lidar/point_noise.hpp"

namespace lviq {

/// The leg velocity measurement: per leg, the mean foot velocity preintegrated over a short
/// window is zero when the foot is planted. No contact detector: a swinging or slipping foot
/// gives a large residual, which the Cauchy weight and the χ² gate turn down or out.
struct LegVelocityConfig {
  double window = 0.02;                ///< [s] joint data preintegrated before each update
  double stance_velocity_sigma = 0.05; ///< [m/s] a planted foot's own motion (rolling, flex)
  double gate_chi2 = 16.27;            ///< drop a leg whose innovation d² exceeds this (χ²₃ 99.9 %)
  double cauchy_scale = 3.0;           ///< c of the Cauchy weight 1/(1 + d²/c²)
  FootVelocityNoise noise;             ///< encoder and gyroscope noise per sample
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

struct LikoConfig {
  int max_iterations = 5;            ///< iterations of the iterated update (re-association each)
  double convergence_eps = 1e-3;     ///< stop when every component of the update is below this
  bool estimate_extrinsic = false;   ///< also update T_imu_lidar (its prior covariance must be > 0)
  /// Fewer matched points: the LiDAR residuals are not used. A young map's few planes, each fitted
  /// to a handful of downsampled returns, have normals wrong by ~1°; the second scan of a VLP-16
  /// matches ~20 points on ~5 of them, and a pose fitted to those tilts by 0.2-0.3° — a tilt the
  /// map then keeps, since every later scan is registered to it (campus_trot, standing still).
  /// Steady-state scans match 700-2000 of the 2000-point budget on every built-in scenario.
  int min_matches = 200;
  /// Points of the scan the update matches at most, evenly spread over it (0: all); map
  /// insertion always takes the whole scan. The update's cost is linear in it. On campus_trot
  /// (~4000 points after the 0.5 m downsampling) 2000 halves the update's time; the ATE moved
  /// within the 2.4-3.5 mm spread that budgets of 1000-3000 gave (docs/liko.md §5).
  int max_points = 2000;
  /// A position direction whose LiDAR information is below this fraction of the largest is
  /// degenerate: the LiDAR's position Jacobians are projected off it (0 keeps everything).
  double degeneracy_ratio = 0.01;
  LidarNoise point_noise;            ///< range-bearing noise of a return
  LegVelocityConfig legs;
  void validate() const;
};

}  // namespace lviq
