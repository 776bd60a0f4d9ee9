// FeatureManager's selection rule: a track enters the window (its inverse depth and the
// factors of all its observations) once min_observations window frames have seen it, or every
// frame of a window that holds fewer.
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "lviq/viko/feature_manager.hpp"
#include "lviq/viko/pose_manifold.hpp"
#include "lviq/viko/sliding_window.hpp"
#include "test_viko_module_scene.hpp"

namespace lviq {
namespace {

using testing::StereoScene;

// The scene's tracks at t restricted to landmark ids in [0, steady) plus `extra` when given.
StereoFrameTracks select(const StereoFrameTracks& all, int steady, int extra) {
  StereoFrameTracks out;
  out.timestamp = all.timestamp;
  for (size_t k = 0; k < all.size(); ++k) {
    if (!(all.ids[k] < steady || all.ids[k] == extra) || !all.has_right[k]) continue;
    out.ids.push_back(all.ids[k]);
    out.track_lengths.push_back(all.track_lengths[k]);
    out.left_pixels.push_back(all.left_pixels[k]);
    out.left_normalized.push_back(all.left_normalized[k]);
    out.has_right.push_back(all.has_right[k]);
    out.right_pixels.push_back(all.right_pixels[k]);
    out.right_normalized.push_back(all.right_normalized[k]);
  }
  return out;
}

struct Rig {
  StereoScene scene;
  std::array<double, 7> T_b_cl{}, T_cl_cr{};
  SlidingWindow window;
  FeatureManager features;
  std::mt19937 rng{3};
  std::vector<int> lengths;
  double t_prev = -1.0;

  explicit Rig(int min_observations) : window(SlidingWindowConfig{}), features(config(min_observations), T_cl_cr.data()) {
    scene.pixel_noise = 0.0;
    const Pose stereo = scene.T_b_cl.inverse() * scene.T_b_cr;
    storePose(scene.T_b_cl.t, scene.T_b_cl.R, T_b_cl.data());
    storePose(stereo.t, stereo.R, T_cl_cr.data());
    auto manifold = std::make_shared<PoseManifold>();
    window.addExternalBlock(T_b_cl.data(), 7, manifold, true);
    window.addExternalBlock(T_cl_cr.data(), 7, manifold, true);
    window.setCameraFrame(T_b_cl.data());
  }
  static FeatureManagerConfig config(int min_observations) {
    FeatureManagerConfig c;
    c.min_observations = min_observations;
    return c;
  }
  // A frame at the true pose seeing landmarks [0, steady) and `extra`.
  long addFrame(double t, int steady, int extra) {
    std::shared_ptr<ImuPreintegration> imu;
    if (t_prev >= 0.0) {
      ImuNoise noise;  // any positive densities: the test only marginalises through this factor
      noise.accel_noise_density = 0.02;
      noise.gyro_noise_density = 0.002;
      noise.accel_random_walk = 0.005;
      noise.gyro_random_walk = 5e-4;
      imu = std::make_shared<ImuPreintegration>(ImuSample{t_prev, Vec3::Zero(), Vec3(0, 0, 9.81)}, Vec3::Zero(),
                                                Vec3::Zero(), noise);
      imu->integrate(ImuSample{t, Vec3::Zero(), Vec3(0, 0, 9.81)});
    }
    const State x = scene.trueState(t);
    Vec9 sb = Vec9::Zero();
    const long id = window.addFrame(t, x.p, x.R, sb, imu);
    features.addFrame(window, id, select(scene.tracks(t, rng, &lengths), steady, extra));
    t_prev = t;
    return id;
  }
};

constexpr int kSteady = 30;  // landmarks [0, kSteady) are given in every frame (when visible)

// A landmark outside the steady ones that both cameras see over t in [0, 0.6].
int lateLandmark(const StereoScene& scene) {
  std::mt19937 rng(1);
  std::vector<int> lengths;
  std::vector<int> seen(scene.landmarks.size(), 0);
  for (int k = 0; k <= 6; ++k) {
    const StereoFrameTracks all = scene.tracks(0.1 * k, rng, &lengths);
    for (size_t i = 0; i < all.size(); ++i) seen[static_cast<size_t>(all.ids[i])] += all.has_right[i];
  }
  for (size_t i = 100; i < seen.size(); ++i) {
    if (seen[i] == 7) return static_cast<int>(i);
  }
  return -1;
}

TEST(FeatureManager, ATrackEntersTheWindowOnceSeenInMinObservationsFrames) {
  Rig rig(3);
  const int kLate = lateLandmark(rig.scene);
  ASSERT_GE(kLate, 0);
  rig.addFrame(0.0, kSteady, -1);
  const int first = rig.features.numFeatures();
  ASSERT_GT(first, 10);  // a young window takes its first frame's tracks at once
  EXPECT_EQ(rig.features.numPending(), 0);

  const long f1 = rig.addFrame(0.1, kSteady, kLate);  // kLate seen once
  ASSERT_TRUE(rig.features.numPending() == 1) << "the late landmark must be visible in both cameras";
  EXPECT_FALSE(rig.features.inWindow(kLate));
  EXPECT_EQ(rig.features.inverseDepthBlock(kLate), nullptr);
  EXPECT_FALSE(rig.features.pointWorld(rig.window, kLate).has_value());
  EXPECT_EQ(rig.features.numConstraining(f1), first);  // only the window's features count

  rig.addFrame(0.2, kSteady, kLate);  // twice: still pending (the window holds 3 frames now)
  EXPECT_FALSE(rig.features.inWindow(kLate));
  const int factors_before = rig.window.numFactors();

  rig.addFrame(0.3, kSteady, kLate);  // three times: in, with the factors of all three observations
  ASSERT_TRUE(rig.features.inWindow(kLate));
  EXPECT_EQ(rig.features.numPending(), 0);
  // Each steady feature adds one reprojection factor for this frame; the late one three
  // (its anchor's right view and two stereo reprojections).
  EXPECT_EQ(rig.window.numFactors() - factors_before, first + 3);
  const Vec3 p = *rig.features.pointWorld(rig.window, kLate);
  EXPECT_LT((p - rig.scene.landmarks[kLate]).norm(), 1e-6);  // the stereo depth it waited with
}

TEST(FeatureManager, OneObservationIsTheFormerBehaviour) {
  Rig rig(1);
  const int kLate = lateLandmark(rig.scene);
  rig.addFrame(0.0, kSteady, -1);
  const int before = rig.window.numFactors();
  rig.addFrame(0.1, kSteady, kLate);
  EXPECT_TRUE(rig.features.inWindow(kLate));
  EXPECT_EQ(rig.features.numPending(), 0);
  // One factor per steady feature seen again, and the new one's anchor factor at once.
  EXPECT_EQ(rig.window.numFactors() - before, rig.features.numFeatures());
}

TEST(FeatureManager, APendingTrackIsReanchoredWhenItsAnchorFrameLeaves) {
  Rig rig(4);
  const int kLate = lateLandmark(rig.scene);
  rig.addFrame(0.0, kSteady, -1);
  rig.addFrame(0.1, kSteady, kLate);
  rig.addFrame(0.2, kSteady, kLate);
  rig.addFrame(0.3, kSteady, -1);
  rig.addFrame(0.4, kSteady, kLate);  // kLate: frames 1, 2, 4 (3 < 4)
  ASSERT_FALSE(rig.features.inWindow(kLate));
  rig.features.marginalizeOldest(rig.window);  // frame 0 leaves: the steady features re-anchor
  rig.features.marginalizeOldest(rig.window);  // frame 1, kLate's anchor, leaves
  EXPECT_FALSE(rig.features.inWindow(kLate));
  EXPECT_GE(rig.features.numPending(), 1);  // kept, anchored in frame 2 with two observations
  rig.addFrame(0.5, kSteady, kLate);
  rig.addFrame(0.6, kSteady, kLate);  // frames 2, 4, 5, 6
  // In now; had it been forgotten with its anchor, frames 5 and 6 would be only 2 of 4.
  ASSERT_TRUE(rig.features.inWindow(kLate));
  EXPECT_LT((*rig.features.pointWorld(rig.window, kLate) - rig.scene.landmarks[kLate]).norm(), 1e-6);
}

}  // namespace
}  // namespace lviq
