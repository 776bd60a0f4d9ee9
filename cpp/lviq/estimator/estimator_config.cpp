#include "lviq/estimator/estimator_config.hpp"

#include <stdexcept>

namespace lviq {
namespace {

struct ModeName {
  EstimatorMode mode;
  const char* name;
};
constexpr ModeName kModes[] = {
    {EstimatorMode::kLio, "lio"},   {EstimatorMode::kLiko, "liko"},           {EstimatorMode::kVio, "vio"},
    {EstimatorMode::kViko, "viko"}, {EstimatorMode::kLegs, "legs"},           {EstimatorMode::kFull, "full"},
    {EstimatorMode::kFullNoLegs, "full_no_legs"}, {EstimatorMode::kFullNoDepth, "full_no_depth"},
};

void fail(const std::string& what) { throw std::invalid_argument("EstimatorConfig: " + what); }

bool isRotation(const Mat3& R) {
  return R.allFinite() && (R.transpose() * R - Mat3::Identity()).norm() < 1e-6 && R.determinant() > 0.0;
}

}  // namespace

const char* toString(EstimatorMode mode) {
  for (const ModeName& m : kModes) {
    if (m.mode == mode) return m.name;
  }
  return "unknown";
}

EstimatorMode parseEstimatorMode(const std::string& name) {
  std::string valid;
  for (const ModeName& m : kModes) {
    if (name == m.name) return m.mode;
    valid += (valid.empty() ? "" : ", ") + std::string(m.name);
  }
  throw std::invalid_argument("unknown estimator mode '" + name + "' (valid: " + valid + ")");
}

bool modeUsesLidar(EstimatorMode mode) {
  return mode != EstimatorMode::kVio && mode != EstimatorMode::kViko && mode != EstimatorMode::kLegs;
}

bool modeUsesLegs(EstimatorMode mode) {
  return mode == EstimatorMode::kLiko || mode == EstimatorMode::kViko || mode == EstimatorMode::kLegs ||
         mode == EstimatorMode::kFull || mode == EstimatorMode::kFullNoDepth;
}

bool modeUsesCamera(EstimatorMode mode) {
  return mode == EstimatorMode::kVio || mode == EstimatorMode::kViko || mode == EstimatorMode::kFull ||
         mode == EstimatorMode::kFullNoLegs || mode == EstimatorMode::kFullNoDepth;
}

bool modeUsesDepthConsistency(EstimatorMode mode) {
  return mode == EstimatorMode::kFull || mode == EstimatorMode::kFullNoLegs;
}

ImuNoise EstimatorConfig::filterImuNoise() const {
  ImuNoise n = imu_noise;
  n.accel_noise_density *= imu_noise_inflation;
  n.gyro_noise_density *= imu_noise_inflation;
  return n;
}

void EstimatorConfig::validate() const {
  const ImuNoise& n = imu_noise;
  if (!(n.accel_noise_density > 0.0) || !(n.gyro_noise_density > 0.0) || !(n.accel_random_walk >= 0.0) ||
      !(n.gyro_random_walk >= 0.0)) {
    fail("IMU noise densities must be > 0 (random walks >= 0)");
  }
  if (!(imu_noise_inflation >= 1.0)) fail("imu_noise_inflation must be >= 1, got " + std::to_string(imu_noise_inflation));
  if (!(propagator.max_dt > 0.0)) fail("propagator.max_dt must be > 0");
  if (!(static_init.gravity > 0.0)) fail("gravity must be > 0, got " + std::to_string(static_init.gravity));
  if (!(map_radius > 0.0)) fail("map_radius must be > 0, got " + std::to_string(map_radius));
  if (!(legs_update_period > 0.0)) fail("legs_update_period must be > 0");
  if (!(max_latency >= 0.0)) fail("max_latency must be >= 0");
  if (viko.window_size < 3) fail("viko.window_size must be >= 3");
  if (!(viko.pixel_sigma > 0.0) || !(viko.huber_px > 0.0)) fail("viko.pixel_sigma and viko.huber_px must be > 0");
  if (!(viko.w_co >= 0.0)) fail("viko.w_co must be >= 0");
  if (viko.max_iterations < 1) fail("viko.max_iterations must be >= 1");
  if (viko.polish_iterations < 0) fail("viko.polish_iterations must be >= 0");
  if (viko.polish_min_outliers < 1) fail("viko.polish_min_outliers must be >= 1");
  if (!(viko.function_tolerance > 0.0 && viko.function_tolerance < 1.0)) {
    fail("viko.function_tolerance must be in (0, 1)");
  }
  if (!(viko.function_tolerance_lidar > 0.0 && viko.function_tolerance_lidar < 1.0)) {
    fail("viko.function_tolerance_lidar must be in (0, 1)");
  }
  if (!(viko.gradient_tolerance > 0.0)) fail("viko.gradient_tolerance must be > 0");
  if (!(viko.model_error_tolerance >= 0.0)) fail("viko.model_error_tolerance must be >= 0");
  if (!(viko.model_error_tolerance_lidar >= 0.0)) fail("viko.model_error_tolerance_lidar must be >= 0");
  if (!(viko.min_mean_intensity >= 0.0)) fail("viko.min_mean_intensity must be >= 0");
  if (viko.tracker.window_size < 3) fail("viko.klt_window must be >= 3 px");
  if (viko.tracker.pyramid_max_level < 0) fail("viko.klt_levels must be >= 0");
  if (viko.tracker.klt_max_iterations < 1) fail("viko.klt_max_iterations must be >= 1");
  if (!(viko.tracker.klt_epsilon >= 0.0)) fail("viko.klt_epsilon must be >= 0 px");
  const InitialUncertainty& u = initial;
  for (double s : {u.position, u.attitude, u.velocity, u.gyro_bias, u.accel_bias, u.gravity, u.extrinsic_rotation,
                   u.extrinsic_translation, u.camera_rotation, u.camera_translation}) {
    if (!(s > 0.0)) fail("initial uncertainties must be > 0");
  }
  for (const Pose* T : {&T_imu_lidar, &T_imu_cam0, &T_imu_cam1}) {
    if (!isRotation(T->R) || !T->t.allFinite()) fail("an extrinsic T_imu_* is not a rigid transform");
  }
  LidarPreprocessorConfig l = lidar;
  l.T_imu_lidar = T_imu_lidar;
  try {
    l.validate();
    map.validate();
    liko.validate();
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
}

}  // namespace lviq
