#pragma once
// The VIKO front end (Sec. III-C-3): FAST corners kept a minimum distance apart, KLT optical
// flow frame to frame (left image) and left to right, each flow checked forward-backward; frame
// to frame by a fundamental-matrix RANSAC on undistorted points, left to right by the epipolar
// line of the calibrated rig. Keyframes by parallax and track count.
#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "lviq/vision/camera_model.hpp"
#include "lviq/vision/triangulation.hpp"

namespace lviq {

struct FeatureTrackerOptions {
  /// Histogram-equalise both images first: the two cameras' exposures differ (EuRoC: by ~10%
  /// in mean grey level), which KLT's brightness constancy does not forgive.
  bool equalize = true;
  int max_features = 150;     ///< features kept per frame
  int min_distance = 25;      ///< px between two features
  int fast_threshold = 10;    ///< FAST intensity threshold
  int grid_cols = 4;          ///< new corners are taken in turn from the cells of this grid,
  int grid_rows = 4;          ///< strongest first, so that they spread over the image
  int pyramid_max_level = 3;  ///< KLT pyramid levels above the image
  int window_size = 21;       ///< KLT window (px)
  /// KLT stops at a pyramid level after this many iterations, or once its step is below
  /// klt_epsilon px (OpenCV's defaults are 30 and 0.01; OpenCV caps them at 100 and 10 px).
  int klt_max_iterations = 30;
  double klt_epsilon = 0.01;
  double max_forward_backward_error = 0.5;  ///< px, tracked there and back again
  double ransac_threshold = 1.0;            ///< px of a pinhole camera with the left focal length
  double ransac_confidence = 0.99;
  /// px: a left-right match must lie this close to the epipolar line of the calibration.
  double stereo_epipolar_threshold = 1.0;
  /// m: a left-right match must triangulate at least this far in front of both cameras. The
  /// epipolar distance cannot tell on which side of the left point a match lies along the line,
  /// so without this a match of non-positive disparity (a repeated texture matched across) passes.
  double stereo_min_depth = 0.05;
  double keyframe_parallax = 10.0;  ///< px: mean parallax to the last keyframe making a keyframe
  int keyframe_min_tracks = 50;     ///< fewer features tracked from the last frame make a keyframe
};

/// The features of one stereo frame, all vectors of the same length (one entry per feature).
struct StereoFrameTracks {
  double timestamp = 0.0;
  std::vector<int64_t> ids;          ///< stable across frames while the feature is tracked
  std::vector<int> track_lengths;    ///< frames in which the feature was seen so far (1 = new)
  std::vector<Vec2> left_pixels;     ///< distorted pixel in the left image
  std::vector<Vec2> left_normalized; ///< undistorted (x/z, y/z) in the left camera
  std::vector<uint8_t> has_right;    ///< 1 when the right image matched the feature
  std::vector<Vec2> right_pixels;    ///< NaN where has_right is 0
  std::vector<Vec2> right_normalized;
  bool is_keyframe = false;
  double parallax = 0.0;    ///< mean parallax to the previous keyframe (px)
  int tracked_from_previous = 0;  ///< features carried over from the previous frame
  size_t size() const { return ids.size(); }
};

class StereoFeatureTracker {
 public:
  /// T_left_right maps right-camera points into the left camera (from the rig's T_imu_cam).
  StereoFeatureTracker(PinholeRadtanCamera left, PinholeRadtanCamera right, const Eigen::Isometry3d& T_left_right,
                       FeatureTrackerOptions options = {});

  /// Tracks the features into this stereo pair (CV_8UC1, the cameras' sizes) and tops them up
  /// with new corners. `right` may be empty for a monocular frame.
  const StereoFrameTracks& track(double timestamp, const cv::Mat& left, const cv::Mat& right);
  /// The result of the last call to track().
  const StereoFrameTracks& last() const { return frame_; }
  const FeatureTrackerOptions& options() const { return options_; }
  const PinholeRadtanCamera& leftCamera() const { return left_camera_; }
  const PinholeRadtanCamera& rightCamera() const { return right_camera_; }
  /// Forget every feature; the next frame starts new tracks (and is a keyframe).
  void reset();

 private:
  // The features being tracked, one entry per feature in each vector.
  struct Features {
    std::vector<cv::Point2f> points;     // left pixels
    std::vector<int64_t> ids;            // increasing: filtering keeps the order
    std::vector<int> lengths;
    std::vector<cv::Point2f> disparity;  // right − left at the last stereo match, NaN if none
    void keep(const std::vector<uint8_t>& mask);
    void clear();
  };

  void trackFromPrevious(const std::vector<cv::Mat>& pyramid);
  void keepMinimumDistance();
  void detectNewCorners(const cv::Mat& image);
  void matchRight(const std::vector<cv::Mat>& left_pyramid, const cv::Mat& right);
  void decideKeyframe();
  /// Undistorted points seen by a pinhole camera with the left focal length (RANSAC units).
  std::vector<cv::Point2f> virtualPixels(const PinholeRadtanCamera& camera,
                                         const std::vector<cv::Point2f>& pixels) const;
  /// Distance (left pixels) of a right match from the calibrated epipolar line of its left point.
  double epipolarDistance(const Vec2& left_normalized, const Vec2& right_normalized) const;

  PinholeRadtanCamera left_camera_, right_camera_;
  Eigen::Isometry3d T_left_right_;
  Eigen::Matrix3d essential_;  // x_lᵀ E x_r = 0
  TriangulationOptions in_front_;  // stereo_min_depth, no far limit: what a match must satisfy
  FeatureTrackerOptions options_;
  // Image buffers kept from frame to frame: OpenCV writes into a buffer of the right size
  // instead of allocating one, and a fresh allocation of this size is fresh pages from the
  // kernel, faulted in and zeroed, on the worker thread (docs/viko_time.md "The tracker's buffers").
  std::vector<cv::Mat> pyramid_;           // the current left image's (the frame before last's buffers)
  std::vector<cv::Mat> previous_pyramid_;  // the last frame's left image's, valid when has_previous_
  std::vector<cv::Mat> right_pyramid_;
  cv::Mat equalized_left_, equalized_right_;
  cv::Mat free_mask_;  // keepMinimumDistance()
  bool has_previous_ = false;
  Features features_;
  std::vector<cv::Point2f> right_points_;  // of the current frame, parallel to features_
  std::vector<uint8_t> right_ok_;
  std::vector<int64_t> keyframe_ids_;  // features of the last keyframe, sorted by id
  std::vector<Vec2> keyframe_normalized_;
  int64_t next_id_ = 0;
  bool has_keyframe_ = false;
  StereoFrameTracks frame_;
};

}  // namespace lviq
