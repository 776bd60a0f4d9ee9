// The Estimator end to end on synthetic worlds: LIO tracks a box room; in a corridor LIO
// drifts along the axis and LIKO (legs) does not; the leg-inertial mode alone is bounded;
// modes, ordering, late data and determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <initializer_list>

#include "test_estimator_world.hpp"

namespace lviq {
namespace {
using namespace lviq::testing;

std::vector<Estimate> ofModule(const std::vector<Estimate>& all, const std::string& module) {
  std::vector<Estimate> out;
  for (const Estimate& e : all) {
    if (e.module == module) out.push_back(e);
  }
  return out;
}

double finalAlongAxisError(const std::vector<Estimate>& est, const Trajectory& traj) {
  const Estimate& e = est.back();
  return std::abs(e.T_world_imu.t.x() - traj.at(e.t).t.x());
}

TEST(Estimator, LioTracksABoxRoomWithinAFewCentimetres) {
  const WorldRun w = makeWorld(false, 10.0, ImuErrors{}, nullptr);
  Estimator est(worldConfig(EstimatorMode::kLio));
  const std::vector<Estimate> all = runWorld(est, w);
  const std::vector<Estimate> lio = ofModule(all, "lio");
  ASSERT_GT(lio.size(), 80u);  // ~85 scans after the 1 s still start, minus the map seed
  const double worst = maxPositionError(lio, w.traj);
  std::printf("[ measured ] box room, lio: max position error %.4f m over %zu scans\n", worst, lio.size());
  EXPECT_LT(worst, 0.05);
  double worst_rot = 0.0;
  int converged = 0;
  for (const Estimate& e : lio) {
    worst_rot = std::max(worst_rot, so3::Log(w.traj.at(e.t).R.transpose() * e.T_world_imu.R).norm());
    converged += static_cast<int>(std::get<std::int64_t>(e.health.at("converged")));
  }
  EXPECT_LT(worst_rot, 0.5 * M_PI / 180.0);
  EXPECT_GT(converged, 0.9 * lio.size());
  EXPECT_EQ(est.counters().scans_before_init, 10);  // the scans ending before 1.1 s
  EXPECT_GT(est.timings().at("liko_update").size(), 80u);
}

TEST(Estimator, InACorridorLioDriftsAlongTheAxisAndLikoDoesNot) {
  const RobotModel robot = test::syntheticRobot();
  ImuErrors errors;
  errors.accel_bias = Vec3(0.1, 0.0, 0.0);  // unknown to the filter, unobservable along the axis
  const WorldRun w = makeWorld(true, 10.0, errors, &robot);

  Estimator lio(worldConfig(EstimatorMode::kLio));
  const std::vector<Estimate> lio_est = ofModule(runWorld(lio, w), "lio");
  Estimator liko(worldConfig(EstimatorMode::kLiko), robot);
  const std::vector<Estimate> liko_est = ofModule(runWorld(liko, w), "liko");
  ASSERT_GT(lio_est.size(), 80u);
  ASSERT_GT(liko_est.size(), 80u);

  // The LiDAR sees the degeneracy: its weakest direction is the corridor axis.
  const Estimate& last = lio_est.back();
  EXPECT_GT(std::abs(std::get<double>(last.health.at("degenerate_direction_x"))), 0.99);
  const double lio_err = finalAlongAxisError(lio_est, w.traj), liko_err = finalAlongAxisError(liko_est, w.traj);
  std::printf("[ measured ] corridor, final along-axis error: lio %.4f m, liko %.4f m\n", lio_err, liko_err);
  EXPECT_GT(lio_err, 0.3) << "LIO should drift along the corridor";
  EXPECT_GT(lio_err, 4.0 * liko_err);
  EXPECT_LT(liko_err, 0.1) << "the legs should hold the along-axis velocity";
  EXPECT_LT(maxPositionError(liko_est, w.traj), 0.2);
  // Swing legs are turned down: on average about one leg of two is used.
  double used = 0.0;
  for (const Estimate& e : liko_est) used += static_cast<double>(std::get<std::int64_t>(e.health.at("legs_used")));
  used /= liko_est.size();
  EXPECT_GT(used, 0.7);
  EXPECT_LT(used, 1.6);
}

TEST(Estimator, LegInertialModeIsBoundedWithoutTheLidar) {
  const RobotModel robot = test::syntheticRobot();
  const WorldRun w = makeWorld(true, 6.0, ImuErrors{}, &robot);
  Estimator est(worldConfig(EstimatorMode::kLegs), robot);
  const std::vector<Estimate> legs = ofModule(runWorld(est, w), "legs");
  ASSERT_GT(legs.size(), 200u);  // every 20 ms for ~5 s
  // Velocity-only aiding: position drifts slowly; over 4.5 s of walking it stays within 15 cm.
  std::printf("[ measured ] corridor, legs only: max position error %.4f m\n", maxPositionError(legs, w.traj));
  EXPECT_LT(maxPositionError(legs, w.traj), 0.15);
  const Estimate& e = legs.back();
  EXPECT_LT((e.velocity - w.traj.velocity(e.t)).norm(), 0.05);
}

// The filter's IMU noise: the sensor's white-noise densities times the inflation, the random
// walks as given; an inflation below 1 (a filter trusting its IMU more than the datasheet) is refused.
TEST(Estimator, FilterImuNoiseInflatesTheWhiteNoiseOnly) {
  EstimatorConfig c = worldConfig(EstimatorMode::kLio);
  c.imu_noise = ImuNoise{2e-3, 2e-4, 3e-4, 2e-5};
  c.imu_noise_inflation = 10.0;
  const ImuNoise n = c.filterImuNoise();
  EXPECT_DOUBLE_EQ(n.accel_noise_density, 2e-2);
  EXPECT_DOUBLE_EQ(n.gyro_noise_density, 2e-3);
  EXPECT_DOUBLE_EQ(n.accel_random_walk, 3e-4);
  EXPECT_DOUBLE_EQ(n.gyro_random_walk, 2e-5);
  c.imu_noise_inflation = 0.5;
  EXPECT_THROW(Estimator{c}, std::invalid_argument);
}

// A VIKO setting refuses each of `refused` and takes `accepted`.
void expectVikoSettingRange(double VikoConfig::*setting, std::initializer_list<double> refused, double accepted) {
  EstimatorConfig c = worldConfig(EstimatorMode::kLio);
  for (double v : refused) {
    c.viko.*setting = v;
    EXPECT_THROW(Estimator{c}, std::invalid_argument) << v;
  }
  c.viko.*setting = accepted;
  EXPECT_NO_THROW(Estimator{c});
}

// The window's stopping rule: a relative cost decrease in (0, 1); no early stop at all is
// what max_iterations is for.
TEST(Estimator, VikoFunctionToleranceOutsideZeroOneIsRefused) {
  expectVikoSettingRange(&VikoConfig::function_tolerance, {0.0, -1e-3, 1.0}, 1e-3);
}

TEST(Estimator, NonPositiveVikoGradientToleranceIsRefused) {
  expectVikoSettingRange(&VikoConfig::gradient_tolerance, {0.0, -1.0, std::nan("")}, 100.0);
}

TEST(Estimator, NegativeVikoModelErrorToleranceIsRefused) {
  expectVikoSettingRange(&VikoConfig::model_error_tolerance, {-1.0, std::nan("")}, 0.0);
  expectVikoSettingRange(&VikoConfig::model_error_tolerance_lidar, {-1.0, std::nan("")}, 0.0);
}

TEST(Estimator, NegativeVikoMinMeanIntensityIsRefused) {
  expectVikoSettingRange(&VikoConfig::min_mean_intensity, {-1.0, std::nan("")}, 0.0);
}

TEST(Estimator, NegativeVikoPolishIterationsAreRefused) {
  EstimatorConfig c = worldConfig(EstimatorMode::kLio);
  c.viko.polish_iterations = -1;
  EXPECT_THROW(Estimator{c}, std::invalid_argument);
  c.viko.polish_iterations = 0;
  EXPECT_NO_THROW(Estimator{c});
  c.viko.polish_min_outliers = 0;
  EXPECT_THROW(Estimator{c}, std::invalid_argument);
}

TEST(Estimator, ModesWithoutTheirModuleAreRefusedOrReported) {
  EstimatorConfig c = worldConfig(EstimatorMode::kVio);
  try {
    Estimator e(c);
    FAIL() << "vio accepted";
  } catch (const std::invalid_argument& err) {
    EXPECT_STREQ(err.what(), "mode vio needs the stereo camera calibration (intrinsics of cam0 and cam1)");
  }
  c.mode = EstimatorMode::kLegs;
  EXPECT_THROW(Estimator e(c), std::invalid_argument);
  EXPECT_THROW(parseEstimatorMode("lvio"), std::invalid_argument);
  EXPECT_EQ(parseEstimatorMode("full_no_depth"), EstimatorMode::kFullNoDepth);

  const WorldRun w = makeWorld(false, 2.5, ImuErrors{}, nullptr);
  Estimator full(worldConfig(EstimatorMode::kFull));
  const std::vector<Estimate> all = runWorld(full, w);
  ASSERT_FALSE(all.empty());
  EXPECT_EQ(std::get<std::string>(all.back().health.at("viko")), "no camera calibration: VIKO not used");
  EXPECT_EQ(std::get<std::string>(all.back().health.at("legs")), "no robot model: legs not used");
}

TEST(Estimator, OutOfOrderArrivalGivesTheSameEstimatesAndLateDataIsCounted) {
  const WorldRun w = makeWorld(false, 3.0, ImuErrors{}, nullptr);
  Estimator in_order(worldConfig(EstimatorMode::kLio));
  const std::vector<Estimate> a = runWorld(in_order, w);
  // Each scan 50 ms late (behind the IMU), within the default 200 ms latency.
  Estimator shuffled(worldConfig(EstimatorMode::kLio));
  std::size_t k = 0;
  for (const ImuSample& s : w.imu) {
    shuffled.addImu(s);
    while (k < w.scans.size() && scanEndTime(w.scans[k]) + 0.05 <= s.t) shuffled.addScan(w.scans[k++]);
  }
  while (k < w.scans.size()) shuffled.addScan(w.scans[k++]);
  shuffled.finish();
  const std::vector<Estimate> b = shuffled.takeEstimates();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t, b[i].t);
    EXPECT_EQ(a[i].T_world_imu.t, b[i].T_world_imu.t) << "estimate " << i;
  }
  // A scan older than what was processed is late: dropped, counted.
  shuffled.addScan(w.scans.front());
  EXPECT_EQ(shuffled.counters().late, 1);
}

TEST(Estimator, SameInputSameOutput) {
  const WorldRun w = makeWorld(false, 3.0, ImuErrors{}, nullptr);
  EstimatorConfig c = worldConfig(EstimatorMode::kLio);
  Estimator one(c);
  c.map.num_threads = 1;
  Estimator two(c);
  const std::vector<Estimate> a = runWorld(one, w), b = runWorld(two, w);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].T_world_imu.t, b[i].T_world_imu.t);
    EXPECT_EQ(a[i].T_world_imu.R, b[i].T_world_imu.R);
  }
}

}  // namespace
}  // namespace lviq
