#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "lviq/vision/feature_tracker.hpp"

namespace lviq {
namespace {

// Random rectangles and discs of random grey levels: plenty of FAST corners everywhere.
cv::Mat texturedImage(int width, int height, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat image(height, width, CV_8UC1, cv::Scalar(128));
  for (int i = 0; i < 600; ++i) {
    const cv::Point a(rng.uniform(-20, width), rng.uniform(-20, height));
    const cv::Scalar grey(rng.uniform(0, 256));
    if (i % 2 == 0) {
      cv::rectangle(image, a, a + cv::Point(rng.uniform(4, 40), rng.uniform(4, 40)), grey, cv::FILLED);
    } else {
      cv::circle(image, a, rng.uniform(3, 20), grey, cv::FILLED);
    }
  }
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0.8);
  return image;
}

cv::Mat shifted(const cv::Mat& image, double dx, double dy) {
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::Mat out;
  cv::warpAffine(image, out, M, image.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

PinholeRadtanCamera pinhole() { return PinholeRadtanCamera(640, 480, 400, 400, 320, 240, {0, 0, 0, 0}); }

// Pure geometric shifts: histogram equalisation off, since the borders the shift brings in
// change each image's histogram a little and with it the grey levels.
FeatureTrackerOptions geometric() {
  FeatureTrackerOptions o;
  o.equalize = false;
  return o;
}

// A rectified rig: the right camera 10 cm to the right of the left one.
Eigen::Isometry3d rig() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.1, 0.0, 0.0);
  return T;
}

TEST(VisionFeatureTracker, DetectsSpreadCornersUpToTheBudget) {
  StereoFeatureTracker tracker(pinhole(), pinhole(), rig());
  const cv::Mat image = texturedImage(640, 480, 1);
  const StereoFrameTracks& f = tracker.track(0.0, image, cv::Mat());
  EXPECT_EQ(static_cast<int>(f.size()), tracker.options().max_features);
  EXPECT_TRUE(f.is_keyframe);
  const double min_distance = tracker.options().min_distance;
  for (size_t i = 0; i < f.size(); ++i) {
    EXPECT_EQ(f.track_lengths[i], 1);
    EXPECT_EQ(f.has_right[i], 0);
    for (size_t j = 0; j < i; ++j) {
      // Corners are kept min_distance apart at integer positions.
      EXPECT_GE((f.left_pixels[i] - f.left_pixels[j]).norm(), min_distance - 1.5);
    }
  }
}

TEST(VisionFeatureTracker, TracksASubpixelShiftWithStableIds) {
  StereoFeatureTracker tracker(pinhole(), pinhole(), rig(), geometric());
  const cv::Mat image = texturedImage(640, 480, 2);
  const StereoFrameTracks first = tracker.track(0.0, image, cv::Mat());
  const StereoFrameTracks& second = tracker.track(0.05, shifted(image, 3.5, -2.25), cv::Mat());
  EXPECT_GE(second.tracked_from_previous, static_cast<int>(0.9 * first.size()));
  int checked = 0;
  std::vector<double> errors;
  for (size_t i = 0; i < second.size(); ++i) {
    if (second.track_lengths[i] != 2) continue;
    const auto it = std::find(first.ids.begin(), first.ids.end(), second.ids[i]);
    ASSERT_NE(it, first.ids.end());
    ++checked;
    // Windows that reach the border see reflected content, which the shift does not move.
    const Vec2& p = second.left_pixels[i];
    if (p.x() < 15 || p.y() < 15 || p.x() > 640 - 15 || p.y() > 480 - 15) continue;
    const Vec2 moved = p - first.left_pixels[static_cast<size_t>(it - first.ids.begin())];
    errors.push_back((moved - Vec2(3.5, -2.25)).norm());
  }
  EXPECT_EQ(checked, second.tracked_from_previous);
  // KLT is sub-pixel accurate; weak corners on edges may slide a little along them.
  std::sort(errors.begin(), errors.end());
  ASSERT_GT(errors.size(), 100u);
  EXPECT_LT(errors[errors.size() / 2], 0.03);
  EXPECT_LT(errors[errors.size() * 95 / 100], 0.1);
  EXPECT_LT(errors.back(), 0.5);
  // New corners fill the budget again with new ids.
  EXPECT_EQ(static_cast<int>(second.size()), tracker.options().max_features);
}

TEST(VisionFeatureTracker, MatchesTheRightImageAtTheDisparity) {
  StereoFeatureTracker tracker(pinhole(), pinhole(), rig(), geometric());
  const cv::Mat left = texturedImage(640, 480, 3);
  const cv::Mat right = shifted(left, -12.0, 0.0);  // a fronto-parallel plane: 12 px disparity
  const StereoFrameTracks& f = tracker.track(0.0, left, right);
  int matched = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    if (!f.has_right[i]) {
      EXPECT_TRUE(std::isnan(f.right_pixels[i].x()));
      continue;
    }
    ++matched;
    EXPECT_NEAR(f.right_pixels[i].x() - f.left_pixels[i].x(), -12.0, 0.1);
    EXPECT_NEAR(f.right_pixels[i].y() - f.left_pixels[i].y(), 0.0, 0.1);
    EXPECT_NEAR(f.right_normalized[i].x() - f.left_normalized[i].x(), -12.0 / 400.0, 0.1 / 400.0);
  }
  // Only features within 12 px of the left border have no partner.
  EXPECT_GE(matched, static_cast<int>(0.85 * f.size()));
}

TEST(VisionFeatureTracker, RejectsStereoMatchesBehindTheRig) {
  // The right image shifted the wrong way: every flow lies on its epipolar line (rows), but at a
  // negative disparity, which no point in front of both cameras gives.
  StereoFeatureTracker tracker(pinhole(), pinhole(), rig(), geometric());
  const cv::Mat left = texturedImage(640, 480, 3);
  const StereoFrameTracks& f = tracker.track(0.0, left, shifted(left, 12.0, 0.0));
  ASSERT_GT(f.size(), 100u);
  for (size_t i = 0; i < f.size(); ++i) EXPECT_EQ(f.has_right[i], 0) << "feature " << i;
  // The same images from a rig with the right camera on the left: in front, so matched (KLT
  // itself finds these flows).
  StereoFeatureTracker mirrored(pinhole(), pinhole(), rig().inverse(), geometric());
  const StereoFrameTracks& g = mirrored.track(0.0, left, shifted(left, 12.0, 0.0));
  EXPECT_GE(std::count(g.has_right.begin(), g.has_right.end(), 1), static_cast<long>(0.85 * g.size()));
}

TEST(VisionFeatureTracker, EqualisationMatchesCamerasOfDifferentExposure) {
  const cv::Mat left = texturedImage(640, 480, 7);
  cv::Mat right;
  shifted(left, -12.0, 0.0).convertTo(right, CV_8U, 0.7, 5.0);  // a darker right camera
  int matched[2] = {0, 0};
  for (bool equalize : {false, true}) {
    FeatureTrackerOptions o;
    o.equalize = equalize;
    StereoFeatureTracker tracker(pinhole(), pinhole(), rig(), o);
    const StereoFrameTracks& f = tracker.track(0.0, left, right);
    for (size_t i = 0; i < f.size(); ++i) {
      if (!f.has_right[i]) continue;
      ++matched[equalize];
      // Without equalisation the brightness change biases KLT; with it matches are tight.
      if (equalize) {
        EXPECT_NEAR(f.right_pixels[i].x() - f.left_pixels[i].x(), -12.0, 0.3);
      }
    }
  }
  EXPECT_GE(matched[1], 0.8 * 150);
  EXPECT_GT(matched[1], matched[0]) << "without equalisation " << matched[0];
}

TEST(VisionFeatureTracker, KeyframesByParallax) {
  StereoFeatureTracker tracker(pinhole(), pinhole(), rig());
  const cv::Mat image = texturedImage(640, 480, 4);
  EXPECT_TRUE(tracker.track(0.0, image, cv::Mat()).is_keyframe);
  // 3 px per frame: the mean parallax reaches 10 px at the fourth frame.
  std::vector<bool> keyframes;
  for (int k = 1; k <= 4; ++k) keyframes.push_back(tracker.track(0.05 * k, shifted(image, 3.0 * k, 0.0), cv::Mat()).is_keyframe);
  EXPECT_EQ(keyframes, (std::vector<bool>{false, false, false, true}));
  EXPECT_NEAR(tracker.last().parallax, 12.0, 0.2);
  // A blank frame loses every track: a keyframe by track count.
  EXPECT_TRUE(tracker.track(0.3, cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), cv::Mat()).is_keyframe);
  EXPECT_EQ(tracker.last().tracked_from_previous, 0);
}

// The definition of the new corners, computed the plain way: FAST at the threshold on the
// whole image, each grid cell's corners strongest first (ties by position), taken in turn from
// the cells when min_distance away from the tracked features and the corners taken before.
std::vector<cv::Point2f> referenceNewCorners(const cv::Mat& image, const std::vector<Vec2>& tracked,
                                             const FeatureTrackerOptions& o) {
  std::vector<cv::KeyPoint> corners;
  cv::FAST(image, corners, o.fast_threshold, true);
  std::vector<std::vector<cv::KeyPoint>> cells(static_cast<size_t>(o.grid_cols * o.grid_rows));
  for (const cv::KeyPoint& c : corners) {
    const int cx = std::min(o.grid_cols - 1, static_cast<int>(c.pt.x * o.grid_cols / image.cols));
    const int cy = std::min(o.grid_rows - 1, static_cast<int>(c.pt.y * o.grid_rows / image.rows));
    cells[static_cast<size_t>(cy * o.grid_cols + cx)].push_back(c);
  }
  for (auto& cell : cells) {
    std::sort(cell.begin(), cell.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
      if (a.response != b.response) return a.response > b.response;
      return a.pt.y != b.pt.y ? a.pt.y < b.pt.y : a.pt.x < b.pt.x;
    });
  }
  cv::Mat free(image.size(), CV_8UC1, cv::Scalar(255));
  for (const Vec2& p : tracked) {
    cv::circle(free, cv::Point(cvRound(p.x()), cvRound(p.y())), o.min_distance, cv::Scalar(0), cv::FILLED);
  }
  std::vector<cv::Point2f> taken;
  std::vector<size_t> next(cells.size(), 0);
  int wanted = o.max_features - static_cast<int>(tracked.size());
  for (bool progress = true; wanted > 0 && progress;) {
    progress = false;
    for (size_t k = 0; k < cells.size() && wanted > 0; ++k) {
      while (next[k] < cells[k].size()) {
        const cv::Point2f c = cells[k][next[k]++].pt;
        const cv::Point pixel(cvRound(c.x), cvRound(c.y));
        if (free.at<uint8_t>(pixel) == 0) continue;
        cv::circle(free, pixel, o.min_distance, cv::Scalar(0), cv::FILLED);
        taken.push_back(c);
        --wanted;
        progress = true;
        break;
      }
    }
  }
  return taken;
}

TEST(VisionFeatureTracker, NewCornersAreTheStrongestFreeFastCornersPerCell) {
  // Full contrast: the strong corners of the first pass are enough in every cell. Low contrast:
  // most corners score below the first pass's threshold and the cells are searched again.
  for (const double contrast : {1.0, 0.2}) {
    cv::Mat image;
    texturedImage(640, 480, 8).convertTo(image, CV_8U, contrast, 128 * (1 - contrast));
    const cv::Mat moved = shifted(image, 2.5, 1.5);
    StereoFeatureTracker tracker(pinhole(), pinhole(), rig(), geometric());
    const StereoFrameTracks first = tracker.track(0.0, image, cv::Mat());
    const std::vector<cv::Point2f> expected_first = referenceNewCorners(image, {}, tracker.options());
    ASSERT_EQ(first.size(), expected_first.size()) << "contrast " << contrast;
    for (size_t i = 0; i < first.size(); ++i) {
      EXPECT_EQ(first.left_pixels[i], Vec2(expected_first[i].x, expected_first[i].y)) << i;
    }
    const StereoFrameTracks& second = tracker.track(0.05, moved, cv::Mat());
    std::vector<Vec2> tracked, added;
    for (size_t i = 0; i < second.size(); ++i) {
      (second.track_lengths[i] > 1 ? tracked : added).push_back(second.left_pixels[i]);
    }
    ASSERT_GT(tracked.size(), 50u);
    const std::vector<cv::Point2f> expected = referenceNewCorners(moved, tracked, tracker.options());
    ASSERT_EQ(added.size(), expected.size()) << "contrast " << contrast;
    ASSERT_GT(added.size(), 0u);
    for (size_t i = 0; i < added.size(); ++i) EXPECT_EQ(added[i], Vec2(expected[i].x, expected[i].y)) << i;
  }
}

TEST(VisionFeatureTracker, LeavesTheInputImagesAlone) {
  const cv::Mat a = texturedImage(640, 480, 6), b = shifted(a, -5, 0);
  const cv::Mat a0 = a.clone(), b0 = b.clone();
  StereoFeatureTracker tracker(pinhole(), pinhole(), rig());
  ASSERT_TRUE(tracker.options().equalize);
  tracker.track(0.0, a, b);
  EXPECT_EQ(cv::countNonZero(a != a0), 0);
  EXPECT_EQ(cv::countNonZero(b != b0), 0);
}

TEST(VisionFeatureTracker, DeterministicAndResettable) {
  const cv::Mat a = texturedImage(640, 480, 5), b = shifted(a, 1.3, 0.7);
  StereoFeatureTracker t1(pinhole(), pinhole(), rig()), t2(pinhole(), pinhole(), rig());
  for (StereoFeatureTracker* t : {&t1, &t2}) {
    t->track(0.0, a, shifted(a, -5, 0));
    t->track(0.05, b, shifted(b, -5, 0));
  }
  EXPECT_EQ(t1.last().ids, t2.last().ids);
  EXPECT_EQ(t1.last().track_lengths, t2.last().track_lengths);
  EXPECT_EQ(t1.last().has_right, t2.last().has_right);
  for (size_t i = 0; i < t1.last().size(); ++i) {
    EXPECT_EQ(t1.last().left_pixels[i], t2.last().left_pixels[i]);
    if (t1.last().has_right[i]) EXPECT_EQ(t1.last().right_pixels[i], t2.last().right_pixels[i]);
  }
  t1.reset();
  const StereoFrameTracks& after = t1.track(0.1, a, cv::Mat());
  EXPECT_TRUE(after.is_keyframe);
  EXPECT_EQ(after.tracked_from_previous, 0);
}

// The tracker keeps its image buffers (pyramids, equalised images, masks) from frame to frame:
// after reset() what they held before must not show in the tracks.
TEST(VisionFeatureTracker, AfterResetTracksAsAFreshTracker) {
  const cv::Mat other = texturedImage(640, 480, 11);
  const cv::Mat a = texturedImage(640, 480, 5);
  const std::vector<cv::Mat> lefts = {a, shifted(a, 1.3, 0.7), shifted(a, 2.9, 1.1), shifted(a, 4.0, 2.2)};
  StereoFeatureTracker used(pinhole(), pinhole(), rig()), fresh(pinhole(), pinhole(), rig());
  for (int k = 0; k < 3; ++k) used.track(0.05 * k, shifted(other, k, 0), shifted(other, k - 6, 0));
  used.reset();
  for (size_t k = 0; k < lefts.size(); ++k) {
    const double t = 1.0 + 0.05 * static_cast<double>(k);
    const StereoFrameTracks& u = used.track(t, lefts[k], shifted(lefts[k], -5, 0));
    const StereoFrameTracks& f = fresh.track(t, lefts[k], shifted(lefts[k], -5, 0));
    ASSERT_EQ(u.size(), f.size()) << "frame " << k;
    EXPECT_EQ(u.tracked_from_previous, f.tracked_from_previous);
    EXPECT_EQ(u.track_lengths, f.track_lengths);
    EXPECT_EQ(u.has_right, f.has_right);
    EXPECT_EQ(u.is_keyframe, f.is_keyframe);
    for (size_t i = 0; i < u.size(); ++i) {
      EXPECT_EQ(u.left_pixels[i], f.left_pixels[i]);
      if (u.has_right[i]) EXPECT_EQ(u.right_pixels[i], f.right_pixels[i]);
    }
  }
  EXPECT_GT(fresh.last().tracked_from_previous, 50);
}

// Median error of the features tracked over a (3.5, -2.25) px shift, and how many were.
std::pair<double, int> shiftError(const FeatureTrackerOptions& options) {
  StereoFeatureTracker tracker(pinhole(), pinhole(), rig(), options);
  const cv::Mat image = texturedImage(640, 480, 2);
  const StereoFrameTracks first = tracker.track(0.0, image, cv::Mat());
  const StereoFrameTracks& second = tracker.track(0.05, shifted(image, 3.5, -2.25), cv::Mat());
  std::vector<double> errors;
  for (size_t i = 0; i < second.size(); ++i) {
    const auto it = std::find(first.ids.begin(), first.ids.end(), second.ids[i]);
    const Vec2& p = second.left_pixels[i];
    if (second.track_lengths[i] != 2 || p.x() < 15 || p.y() < 15 || p.x() > 625 || p.y() > 465) continue;
    errors.push_back((p - first.left_pixels[static_cast<size_t>(it - first.ids.begin())] - Vec2(3.5, -2.25)).norm());
  }
  std::sort(errors.begin(), errors.end());
  return {errors.empty() ? 1e9 : errors[errors.size() / 2], second.tracked_from_previous};
}

TEST(VisionFeatureTracker, KltStopsByItsIterationCapAndTolerance) {
  // On the full-resolution image alone a 4 px shift takes KLT several iterations: capped at
  // one, or stopped by a tolerance of 2 px, its tracks end short of the shift.
  FeatureTrackerOptions o = geometric();
  o.pyramid_max_level = 0;
  const auto [converged, n_converged] = shiftError(o);
  EXPECT_LT(converged, 0.03);
  EXPECT_GT(n_converged, 100);
  FeatureTrackerOptions capped = o;
  capped.klt_max_iterations = 1;
  FeatureTrackerOptions loose = o;
  loose.klt_epsilon = 2.0;
  for (const FeatureTrackerOptions& short_of_it : {capped, loose}) {
    const auto [error, n] = shiftError(short_of_it);
    EXPECT_TRUE(error > 10 * converged || n < n_converged / 2) << error << " px, " << n << " tracked";
  }
}

TEST(VisionFeatureTracker, RejectsInvalidOptions) {
  FeatureTrackerOptions o;
  o.klt_max_iterations = 0;
  EXPECT_THROW(StereoFeatureTracker(pinhole(), pinhole(), rig(), o), std::invalid_argument);
  o = FeatureTrackerOptions();
  o.klt_epsilon = -0.1;
  EXPECT_THROW(StereoFeatureTracker(pinhole(), pinhole(), rig(), o), std::invalid_argument);
  o = FeatureTrackerOptions();
  o.window_size = 2;
  EXPECT_THROW(StereoFeatureTracker(pinhole(), pinhole(), rig(), o), std::invalid_argument);
  o = FeatureTrackerOptions();
  o.stereo_min_depth = -1.0;
  EXPECT_THROW(StereoFeatureTracker(pinhole(), pinhole(), rig(), o), std::invalid_argument);
}

TEST(VisionFeatureTracker, RejectsImagesThatDoNotFitTheCamera) {
  StereoFeatureTracker tracker(pinhole(), pinhole(), rig());
  EXPECT_THROW(tracker.track(0.0, cv::Mat(480, 600, CV_8UC1), cv::Mat()), std::invalid_argument);
  EXPECT_THROW(tracker.track(0.0, cv::Mat(480, 640, CV_8UC3), cv::Mat()), std::invalid_argument);
  EXPECT_THROW(tracker.track(0.0, cv::Mat(480, 640, CV_8UC1), cv::Mat(240, 320, CV_8UC1)), std::invalid_argument);
}

}  // namespace
}  // namespace lviq
