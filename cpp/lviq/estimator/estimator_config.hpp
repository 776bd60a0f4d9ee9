#pragma once
// Everything the Estimator is configured with, one typed struct (dumped with every result by
// the Python pipeline through the bindings' to_dict).
#include <string>

#include "lviq/imu/imu_propagator.hpp"
#include "lviq/imu/static_initializer.hpp"
#include "lviq/lidar/preprocessor.hpp"
#include "lviq/liko/liko_config.hpp"
#include "lviq/viko/viko_module.hpp"
#include "lviq/voxelmap/voxel_map_config.hpp"

namespace lviq {

/// Which modules run (the structure of the paper's Table I). lio: IMU + LiDAR; liko: + legs
/// (LIKO); legs: IMU + legs only (the leg-inertial baseline); vio: IMU + stereo (VIKO without
/// legs); viko: + legs; full: LIKO and VIKO alternating, with legs and depth consistency
/// ("Ours"); full_no_legs: without legs ("+Depth consistency"); full_no_depth: without depth
/// consistency ("+Joint").
enum class EstimatorMode { kLio, kLiko, kVio, kViko, kLegs, kFull, kFullNoLegs, kFullNoDepth };

const char* toString(EstimatorMode mode);
/// Throws std::invalid_argument listing the valid names.
EstimatorMode parseEstimatorMode(const std::string& name);
bool modeUsesLidar(EstimatorMode mode);
bool modeUsesLegs(EstimatorMode mode);
bool modeUsesCamera(EstimatorMode mode);
/// Modes whose VIKO window carries the depth-consistency factor (eqs. 15-16): full, full_no_legs.
bool modeUsesDepthConsistency(EstimatorMode mode);

/// Standard deviations of the state at initialisation (the static initializer's estimate).
struct InitialUncertainty {
  double position = 1e-3;             ///< [m]
  double attitude = 0.01;             ///< [rad] roll, pitch (and yaw, whose value is a convention)
  double velocity = 0.01;             ///< [m/s]
  double gyro_bias = 1e-3;            ///< [rad/s]
  double accel_bias = 0.05;           ///< [m/s²]
  double gravity = 1e-4;              ///< [m/s², on S2]
  double extrinsic_rotation = 0.01;   ///< [rad] T_imu_lidar, only with liko.estimate_extrinsic
  double extrinsic_translation = 0.02;///< [m]
  double camera_rotation = 0.005;     ///< [rad] T_imu_cam0/1, only with viko.estimate_extrinsics
  double camera_translation = 0.005;  ///< [m]
};

struct EstimatorConfig {
  EstimatorMode mode = EstimatorMode::kLiko;
  ImuNoise imu_noise;                   ///< the sensor's (datasheet, calibration)
  /// The white-noise densities the filter and the window use are the sensor's times this. On a
  /// walking robot the accelerometer and gyro also measure the trunk's touchdown vibration,
  /// which a still calibration does not see; with the datasheet values the window trusts its
  /// IMU factors over the images and the LiDAR (on the simulator's trot: campus_trot, 60 s,
  /// mode full 13.2 mm ATE at 1, 2.3 mm at 10; docs/estimator.md). VINS-Fusion's EuRoC config
  /// inflates its densities ~50x over EuRoC's sensor.yaml.
  double imu_noise_inflation = 10.0;
  /// imu_noise with the white-noise densities times imu_noise_inflation (random walks as given).
  ImuNoise filterImuNoise() const;
  ImuPropagatorConfig propagator;
  StaticInitializerConfig static_init;  ///< its `gravity` is the nominal magnitude
  LidarPreprocessorConfig lidar;        ///< its T_imu_lidar is replaced by this struct's
  VoxelMapConfig map;
  double map_radius = 100.0;            ///< [m] voxels farther from the robot are evicted
  LikoConfig liko;                      ///< joint noise: liko.legs.noise
  /// The VIKO window; its use_depth_consistency is set from the mode, use_legs from the mode
  /// and viko_foot_factors.
  VikoConfig viko;
  /// Foot factors (eq. 12) inside the VIKO window. Off by default: on the simulator's corridor
  /// they still make `full` worse (docs/viko.md "The foot factor"); the legs then enter through
  /// the filter (LIKO's leg residual at each scan, or in mode viko a leg update every
  /// legs_update_period, as in mode legs) and reach the window through its prior.
  bool viko_foot_factors = false;
  /// OpenCV's parallel loops in the front end (KLT, pyramids) on its worker threads. Off by
  /// default: on few cores those workers take the core the estimator's thread needs, and the
  /// splitting costs CPU (docs/viko_time.md "OpenCV's loops on the front end's thread"); the tracks
  /// are the same either way.
  bool front_end_opencv_threads = false;
  double legs_update_period = 0.02;     ///< [s] of joint data between leg updates (modes legs, viko)
  double max_latency = 0.2;             ///< [s] a measurement is processed once the newest
                                        ///< time seen is this much later; older arrivals are late
  InitialUncertainty initial;
  Pose T_imu_lidar, T_imu_cam0, T_imu_cam1;
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

}  // namespace lviq
