// Frames too dark to track (VikoConfig::min_mean_intensity): VikoModule::track hands no tracks
// for them and ends the tracks it had, the frame fails as a "dark image" (the window restarts),
// and the next lit frame starts new tracks whose ids follow the old ones (the feature manager
// never sees an id twice). With the threshold at 0 the same dark frame is tracked.
#include <gtest/gtest.h>

#include <algorithm>

#include "lviq/viko/viko_module.hpp"
#include "test_viko_module_scene.hpp"

namespace lviq {
namespace {

using testing::sceneNoise;
using testing::StereoScene;
using testing::texturedImage;

// The textured image scaled down to a mean grey level of about 1.6, as a camera without gain
// at night (the simulator's dark spans have a mean of 1.2).
cv::Mat darkened(const cv::Mat& image) {
  cv::Mat dark;
  image.convertTo(dark, CV_8UC1, 0.015);
  return dark;
}

TEST(VikoDarkFrames, ADarkFrameIsNotTrackedAndEndsTheTracks) {
  const StereoScene scene;
  const Pose T_left_right = scene.T_b_cl.inverse() * scene.T_b_cr;
  VikoConfig config;
  ASSERT_GT(config.min_mean_intensity, 0.0);  // on by default
  VikoModule viko(config, scene.cam, scene.cam, sceneNoise());
  const cv::Mat left = texturedImage(scene.cam, 0), right = texturedImage(scene.cam, 1);
  const TrackedFrame lit = viko.track(0.0, left, right, T_left_right);
  ASSERT_GT(lit.tracks.size(), 20u);
  const TrackedFrame again = viko.track(0.05, left, right, T_left_right);
  EXPECT_GT(again.tracks.tracked_from_previous, 20);

  const cv::Mat dark_left = darkened(left), dark_right = darkened(right);
  ASSERT_LT(cv::mean(dark_left)[0], config.min_mean_intensity);
  const TrackedFrame dark = viko.track(0.1, dark_left, dark_right, T_left_right);
  EXPECT_EQ(dark.tracks.size(), 0u);
  EXPECT_EQ(dark.tracks.timestamp, 0.1);
  EXPECT_TRUE(dark.superpixel_labels.empty());
  EXPECT_LT(dark.mean_intensity, config.min_mean_intensity);
  const State prior = scene.trueState(0.1);
  const VikoResult r = viko.processTracked(dark, prior, testing::initialCovariance());
  EXPECT_FALSE(r.updated);
  EXPECT_EQ(r.failure.rfind("dark image (mean grey level 1)", 0), 0u) << r.failure;
  EXPECT_EQ(viko.numFrames(), 0);

  const TrackedFrame back = viko.track(0.15, left, right, T_left_right);
  EXPECT_EQ(back.tracks.tracked_from_previous, 0);  // new tracks, not the ones before the dark
  ASSERT_GT(back.tracks.size(), 20u);
  EXPECT_GT(*std::min_element(back.tracks.ids.begin(), back.tracks.ids.end()),
            *std::max_element(again.tracks.ids.begin(), again.tracks.ids.end()));

  config.min_mean_intensity = 0.0;
  VikoModule every(config, scene.cam, scene.cam, sceneNoise());
  every.track(0.0, left, right, T_left_right);
  EXPECT_GT(every.track(0.1, dark_left, dark_right, T_left_right).tracks.size(), 0u);
}

}  // namespace
}  // namespace lviq
