// Depth consistency's superpixels computed with the tracking (VikoModule::track, the
// estimator's front-end thread) instead of in the window's step: track() hands the left image's
// SEEDS labels with the tracks, and the window given those labels gives the same result, bit
// for bit, as the window running SEEDS on the image itself.
#include <gtest/gtest.h>

#include <random>

#include "lviq/imu/imu_propagator.hpp"
#include "lviq/viko/viko_module.hpp"
#include "test_viko_module_scene.hpp"

namespace lviq {
namespace {

using testing::sceneNoise;
using testing::StereoScene;
using testing::texturedImage;

TEST(VikoSuperpixelLabels, TrackHandsTheLeftImagesLabelsWithDepthConsistencyOnly) {
  const StereoScene scene;
  const Pose T_left_right = scene.T_b_cl.inverse() * scene.T_b_cr;
  VikoConfig config;
  config.use_depth_consistency = true;
  VikoModule with(config, scene.cam, scene.cam, sceneNoise());
  config.use_depth_consistency = false;
  VikoModule without(config, scene.cam, scene.cam, sceneNoise());
  SuperpixelDepthGrouper grouper(scene.cam, config.superpixels);
  for (int k = 0; k < 3; ++k) {
    const cv::Mat left = texturedImage(scene.cam, k), right = texturedImage(scene.cam, k + 1);
    const TrackedFrame a = with.track(0.1 * k, left, right, T_left_right);
    const TrackedFrame b = without.track(0.1 * k, left, right, T_left_right);
    ASSERT_FALSE(a.superpixel_labels.empty());
    EXPECT_EQ(cv::countNonZero(a.superpixel_labels != grouper.segment(left)), 0);
    EXPECT_TRUE(b.superpixel_labels.empty());
    EXPECT_EQ(b.superpixels_ms, 0.0);
    // The labels step does not change the tracking.
    EXPECT_EQ(a.tracks.ids, b.tracks.ids);
    EXPECT_EQ(a.tracks.left_pixels, b.tracks.left_pixels);
  }
}

TEST(VikoSuperpixelLabels, TheWindowGivenTheLabelsGivesTheSameResultAsSeedsOnTheImage) {
  const StereoScene scene;
  const ImuNoise n = sceneNoise();
  VikoConfig config;
  config.use_depth_consistency = true;
  config.w_co = 1.0;  // a strong pull: a difference in the cells would show in the states
  VikoModule on_image(config, scene.cam, scene.cam, n), on_labels(config, scene.cam, scene.cam, n);
  SuperpixelDepthGrouper grouper(scene.cam, config.superpixels);  // as track() would, ahead
  std::mt19937 rng(11);
  const double dt = 1.0 / 200.0;
  State x0 = scene.trueState(0.0);
  x0.ba.setZero();
  x0.bg.setZero();
  const StateCovariance P0 = testing::initialCovariance();
  ImuPropagator filter(n);
  const ImuSample s0 = scene.imu(0.0, n, dt, rng);
  filter.initialize(x0, P0, s0);
  on_image.addImu(s0);
  on_labels.addImu(s0);
  std::vector<int> lengths;
  int updates = 0, depth_factors = 0;
  for (int k = 1; k <= 200; ++k) {
    const double t = k * dt;
    const ImuSample s = scene.imu(t, n, dt, rng);
    filter.propagate(s);
    on_image.addImu(s);
    on_labels.addImu(s);
    if (k % 20 != 0) continue;  // 10 Hz camera
    const std::vector<Vec3> lidar = scene.lidarPoints(4000, rng);
    on_image.addLidarPointsWorld(t, lidar);
    on_labels.addLidarPointsWorld(t, lidar);
    TrackedFrame frame;
    frame.t = t;
    frame.tracks = scene.tracks(t, rng, &lengths);
    frame.tracks.is_keyframe = (k / 20) % 2 == 0;
    const cv::Mat image = texturedImage(scene.cam, k);
    frame.mean_intensity = cv::mean(image)[0];
    frame.superpixel_labels = grouper.segment(image);
    const VikoResult a = on_image.processTracks(t, frame.tracks, filter.state(), filter.covariance(), image);
    const VikoResult b = on_labels.processTracked(frame, filter.state(), filter.covariance());
    ASSERT_EQ(a.updated, b.updated) << a.failure << " / " << b.failure;
    EXPECT_EQ(a.health.depth_factors, b.health.depth_factors);
    EXPECT_EQ(a.health.ndt_cells, b.health.ndt_cells);
    EXPECT_EQ(a.state.p, b.state.p);
    EXPECT_EQ(a.state.R, b.state.R);
    EXPECT_EQ(a.state.v, b.state.v);
    EXPECT_EQ(a.covariance, b.covariance);
    depth_factors += a.health.depth_factors;
    if (a.updated) {
      filter.setState(a.state, a.covariance);
      ++updates;
    }
  }
  EXPECT_GE(updates, 8);
  EXPECT_GT(depth_factors, 100);  // the labels were used
}

}  // namespace
}  // namespace lviq
