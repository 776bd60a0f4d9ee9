#include "lviq/vision/feature_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <stdexcept>
#include <utility>

#include "lviq/math/so3.hpp"
#include "lviq/vision/corner_selection.hpp"

namespace lviq {
namespace {

// A fundamental matrix needs eight correspondences; with fewer RANSAC is skipped and the
// forward-backward check alone decides.
constexpr size_t kMinRansacPoints = 8;
const cv::Point2f kNoDisparity(std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::quiet_NaN());

template <typename T>
void keepIf(std::vector<T>& values, const std::vector<uint8_t>& keep) {
  size_t j = 0;
  for (size_t i = 0; i < values.size(); ++i) {
    if (keep[i]) values[j++] = values[i];
  }
  values.resize(j);
}

bool inside(const cv::Point2f& p, const cv::Size& size, float border) {
  return p.x >= border && p.y >= border && p.x <= size.width - 1 - border && p.y <= size.height - 1 - border;
}

void checkImage(const cv::Mat& image, const PinholeRadtanCamera& camera, const char* which) {
  if (image.type() != CV_8UC1) {
    throw std::invalid_argument(std::string("feature tracker: the ") + which + " image must be 8-bit mono");
  }
  if (image.cols != camera.width() || image.rows != camera.height()) {
    throw std::invalid_argument(std::string("feature tracker: the ") + which + " image is " +
                                std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                ", the camera model says " + std::to_string(camera.width()) + "x" +
                                std::to_string(camera.height()));
  }
}

// Pyramidal LK from `from` to `to` over `levels` pyramid levels (from `moved` as the guess when
// use_guess), then back from the original positions on the full-resolution image only, since
// a correct match lands there; a point passes when both directions converge, it returns within
// max_error and lands inside.
std::vector<uint8_t> trackForwardBackward(const std::vector<cv::Mat>& from, const std::vector<cv::Mat>& to,
                                          const std::vector<cv::Point2f>& points, std::vector<cv::Point2f>& moved,
                                          const FeatureTrackerOptions& o, const cv::Size& size, bool use_guess,
                                          int levels) {
  const cv::Size win(o.window_size, o.window_size);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, o.klt_max_iterations, o.klt_epsilon);
  std::vector<uint8_t> status, back_status;
  cv::calcOpticalFlowPyrLK(from, to, points, moved, status, cv::noArray(), win, levels, criteria,
                           use_guess ? cv::OPTFLOW_USE_INITIAL_FLOW : 0);
  std::vector<cv::Point2f> back = points;
  cv::calcOpticalFlowPyrLK(to, from, moved, back, back_status, cv::noArray(), win, 0, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
  const double max2 = o.max_forward_backward_error * o.max_forward_backward_error;
  for (size_t i = 0; i < status.size(); ++i) {
    const cv::Point2f d = back[i] - points[i];
    status[i] = status[i] && back_status[i] && d.dot(d) <= max2 && inside(moved[i], size, 1.0f);
  }
  return status;
}

}  // namespace

void StereoFeatureTracker::Features::keep(const std::vector<uint8_t>& mask) {
  keepIf(points, mask);
  keepIf(ids, mask);
  keepIf(lengths, mask);
  keepIf(disparity, mask);
}

void StereoFeatureTracker::Features::clear() { keep(std::vector<uint8_t>(points.size(), 0)); }

StereoFeatureTracker::StereoFeatureTracker(PinholeRadtanCamera left, PinholeRadtanCamera right,
                                           const Eigen::Isometry3d& T_left_right, FeatureTrackerOptions options)
    : left_camera_(std::move(left)), right_camera_(std::move(right)), T_left_right_(T_left_right),
      essential_(so3::hat(T_left_right.translation()) * T_left_right.linear()), options_(options) {
  if (options_.max_features <= 0 || options_.min_distance < 0 || options_.window_size < 3 ||
      options_.pyramid_max_level < 0 || options_.grid_cols < 1 || options_.grid_rows < 1 ||
      options_.klt_max_iterations < 1 || !(options_.klt_epsilon >= 0.0) || !(options_.stereo_min_depth >= 0.0)) {
    throw std::invalid_argument("feature tracker: invalid options");
  }
  in_front_.min_depth = options_.stereo_min_depth;
  in_front_.max_depth = std::numeric_limits<double>::infinity();
  in_front_.min_ray_angle = 0.0;  // far points (tiny positive disparity) are matches too
}

void StereoFeatureTracker::reset() {
  has_previous_ = false;
  features_.clear();
  keyframe_ids_.clear();
  keyframe_normalized_.clear();
  has_keyframe_ = false;
  frame_ = StereoFrameTracks{};
}

std::vector<cv::Point2f> StereoFeatureTracker::virtualPixels(const PinholeRadtanCamera& camera,
                                                             const std::vector<cv::Point2f>& pixels) const {
  std::vector<cv::Point2f> out;
  out.reserve(pixels.size());
  const double f = left_camera_.fx();
  for (const cv::Point2f& p : pixels) {
    const Vec2 xy = camera.undistort(Vec2(p.x, p.y));
    out.emplace_back(static_cast<float>(f * xy.x()), static_cast<float>(f * xy.y()));
  }
  return out;
}

double StereoFeatureTracker::epipolarDistance(const Vec2& left_normalized, const Vec2& right_normalized) const {
  const Eigen::Vector3d line = essential_ * right_normalized.homogeneous();  // in the left image
  return std::abs(left_normalized.homogeneous().dot(line)) / line.head<2>().norm() * left_camera_.fx();
}

const StereoFrameTracks& StereoFeatureTracker::track(double timestamp, const cv::Mat& raw_left, const cv::Mat& raw_right) {
  checkImage(raw_left, left_camera_, "left");
  if (!raw_right.empty()) checkImage(raw_right, right_camera_, "right");
  // Own buffers: equalising into the callers' images would change them.
  cv::Mat left = raw_left, right = raw_right;
  if (options_.equalize) {
    cv::equalizeHist(raw_left, equalized_left_);
    left = equalized_left_;
    if (!raw_right.empty()) {
      cv::equalizeHist(raw_right, equalized_right_);
      right = equalized_right_;
    }
  }
  cv::buildOpticalFlowPyramid(left, pyramid_, cv::Size(options_.window_size, options_.window_size),
                              options_.pyramid_max_level);
  trackFromPrevious(pyramid_);
  for (int& length : features_.lengths) ++length;
  keepMinimumDistance();
  const int tracked = static_cast<int>(features_.points.size());
  detectNewCorners(left);
  matchRight(pyramid_, right);
  std::swap(previous_pyramid_, pyramid_);  // the old previous pyramid's buffers take the next image
  has_previous_ = true;

  frame_ = StereoFrameTracks{};
  frame_.timestamp = timestamp;
  frame_.tracked_from_previous = tracked;
  frame_.ids = features_.ids;
  frame_.track_lengths = features_.lengths;
  frame_.has_right = right_ok_;
  const Vec2 nan = Vec2::Constant(std::numeric_limits<double>::quiet_NaN());
  for (size_t i = 0; i < features_.points.size(); ++i) {
    const Vec2 px(features_.points[i].x, features_.points[i].y);
    frame_.left_pixels.push_back(px);
    frame_.left_normalized.push_back(left_camera_.undistort(px));
    const Vec2 rpx(right_points_[i].x, right_points_[i].y);
    frame_.right_pixels.push_back(right_ok_[i] ? rpx : nan);
    frame_.right_normalized.push_back(right_ok_[i] ? right_camera_.undistort(rpx) : nan);
  }
  decideKeyframe();
  return frame_;
}

void StereoFeatureTracker::trackFromPrevious(const std::vector<cv::Mat>& pyramid) {
  if (!has_previous_ || features_.points.empty()) return;
  std::vector<cv::Point2f> next;
  const std::vector<uint8_t> status =
      trackForwardBackward(previous_pyramid_, pyramid, features_.points, next, options_,
                           cv::Size(left_camera_.width(), left_camera_.height()), false, options_.pyramid_max_level);
  std::vector<cv::Point2f> previous = features_.points;
  keepIf(previous, status);
  keepIf(next, status);
  features_.keep(status);
  features_.points = next;
  if (next.size() < kMinRansacPoints) return;
  std::vector<uint8_t> inliers;
  cv::findFundamentalMat(virtualPixels(left_camera_, previous), virtualPixels(left_camera_, next), cv::FM_RANSAC,
                         options_.ransac_threshold, options_.ransac_confidence, inliers);
  if (inliers.size() == next.size()) features_.keep(inliers);
}

void StereoFeatureTracker::keepMinimumDistance() {
  // Long tracks first: they carry the most constraints in the window.
  const std::vector<cv::Point2f>& points = features_.points;
  std::vector<size_t> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return features_.lengths[a] > features_.lengths[b]; });
  cv::Mat& free = free_mask_;
  free.create(left_camera_.height(), left_camera_.width(), CV_8UC1);
  free.setTo(cv::Scalar(255));
  std::vector<uint8_t> keep(points.size(), 0);
  for (size_t i : order) {
    const cv::Point pixel(cvRound(points[i].x), cvRound(points[i].y));
    if (free.at<uint8_t>(pixel) == 0) continue;
    keep[i] = 1;
    cv::circle(free, pixel, options_.min_distance, cv::Scalar(0), cv::FILLED);
  }
  features_.keep(keep);
}

void StereoFeatureTracker::detectNewCorners(const cv::Mat& image) {
  const int wanted = options_.max_features - static_cast<int>(features_.points.size());
  for (const cv::Point2f& c : selectNewCorners(image, features_.points, wanted, options_.min_distance,
                                               options_.fast_threshold, options_.grid_cols, options_.grid_rows)) {
    features_.points.push_back(c);
    features_.ids.push_back(next_id_++);
    features_.lengths.push_back(1);
    features_.disparity.push_back(kNoDisparity);
  }
}

void StereoFeatureTracker::matchRight(const std::vector<cv::Mat>& left_pyramid, const cv::Mat& right) {
  const size_t n = features_.points.size();
  right_points_.assign(n, cv::Point2f(0, 0));
  right_ok_.assign(n, 0);
  if (right.empty() || n == 0) {
    features_.disparity.assign(n, kNoDisparity);
    return;
  }
  cv::buildOpticalFlowPyramid(right, right_pyramid_, cv::Size(options_.window_size, options_.window_size),
                              options_.pyramid_max_level);
  const cv::Size size(right_camera_.width(), right_camera_.height());
  // Close points have large disparities that the pyramid alone does not reach: tracked
  // features start at their last disparity (one pyramid level is then enough), new ones at
  // zero, and those that fail are retried at the disparity of the nearest matched feature.
  const auto match = [&](const std::vector<size_t>& which, const std::vector<cv::Point2f>& guess, int levels) {
    if (which.empty()) return;
    std::vector<cv::Point2f> from, moved = guess;
    for (size_t i : which) from.push_back(features_.points[i]);
    const std::vector<uint8_t> status =
        trackForwardBackward(left_pyramid, right_pyramid_, from, moved, options_, size, true, levels);
    for (size_t k = 0; k < which.size(); ++k) {
      if (!status[k]) continue;
      const size_t i = which[k];
      const Vec2 l = left_camera_.undistort(Vec2(from[k].x, from[k].y));
      const Vec2 r = right_camera_.undistort(Vec2(moved[k].x, moved[k].y));
      if (epipolarDistance(l, r) > options_.stereo_epipolar_threshold) continue;
      if (!triangulateStereo(T_left_right_, l, r, in_front_)) continue;
      right_points_[i] = moved[k];
      right_ok_[i] = 1;
    }
  };
  std::vector<size_t> known, unknown;
  std::vector<cv::Point2f> known_guess, unknown_guess;
  for (size_t i = 0; i < n; ++i) {
    const cv::Point2f& d = features_.disparity[i];
    if (std::isnan(d.x)) {
      unknown.push_back(i);
      unknown_guess.push_back(features_.points[i]);
    } else {
      known.push_back(i);
      known_guess.push_back(features_.points[i] + d);
    }
  }
  match(known, known_guess, std::min(1, options_.pyramid_max_level));
  match(unknown, unknown_guess, options_.pyramid_max_level);
  std::vector<size_t> retry;
  std::vector<cv::Point2f> guess;
  for (size_t i = 0; i < n; ++i) {
    if (right_ok_[i]) continue;
    double best = std::numeric_limits<double>::infinity();
    cv::Point2f d(0, 0);
    for (size_t j = 0; j < n; ++j) {
      if (!right_ok_[j]) continue;
      const cv::Point2f e = features_.points[j] - features_.points[i];
      if (e.dot(e) < best) {
        best = e.dot(e);
        d = right_points_[j] - features_.points[j];
      }
    }
    if (std::isinf(best)) continue;
    retry.push_back(i);
    guess.push_back(features_.points[i] + d);
  }
  match(retry, guess, options_.pyramid_max_level);
  for (size_t i = 0; i < n; ++i) {
    features_.disparity[i] = right_ok_[i] ? right_points_[i] - features_.points[i] : kNoDisparity;
  }
}

void StereoFeatureTracker::decideKeyframe() {
  // Mean parallax (undistorted, in pixels of the left focal length) of the features this
  // frame shares with the last keyframe.
  double sum = 0.0;
  int common = 0;
  for (size_t i = 0; i < frame_.size(); ++i) {
    const auto it = std::lower_bound(keyframe_ids_.begin(), keyframe_ids_.end(), frame_.ids[i]);
    if (it == keyframe_ids_.end() || *it != frame_.ids[i]) continue;
    const Vec2& then = keyframe_normalized_[static_cast<size_t>(it - keyframe_ids_.begin())];
    sum += (frame_.left_normalized[i] - then).norm() * left_camera_.fx();
    ++common;
  }
  frame_.parallax = common > 0 ? sum / common : 0.0;
  frame_.is_keyframe = !has_keyframe_ || common == 0 || frame_.tracked_from_previous < options_.keyframe_min_tracks ||
                       frame_.parallax >= options_.keyframe_parallax;
  if (!frame_.is_keyframe) return;
  has_keyframe_ = true;
  keyframe_ids_ = frame_.ids;
  keyframe_normalized_ = frame_.left_normalized;
}

}  // namespace lviq
