#include "lviq/vision/superpixel_depth.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <utility>

namespace lviq {
namespace {
// Points whose normalized coordinates lie this much beyond the image border's are dropped
// before the distortion polynomial, which folds back far outside the calibrated field of view.
constexpr double kBoundMargin = 1.05;
}  // namespace

int SuperpixelDepthMap::labelAt(const Vec2& pixel) const {
  const int u = static_cast<int>(std::floor(pixel.x() / downscale));
  const int v = static_cast<int>(std::floor(pixel.y() / downscale));
  if (labels.empty() || u < 0 || v < 0 || u >= labels.cols || v >= labels.rows) return -1;
  return labels.at<int>(v, u);
}

int SuperpixelDepthMap::cellAt(const Vec2& pixel) const {
  const int label = labelAt(pixel);
  if (label < 0 || label >= static_cast<int>(cell_of_label.size())) return -1;
  return cell_of_label[static_cast<size_t>(label)];
}

std::optional<NdtCell> fitNdtCell(const std::vector<Eigen::Vector3d>& points, const SuperpixelDepthOptions& options) {
  const int n = static_cast<int>(points.size());
  if (n < std::max(options.min_points, 2)) return std::nullopt;
  NdtCell cell;
  cell.num_points = n;
  for (const Eigen::Vector3d& p : points) cell.mean += p;
  cell.mean /= n;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) scatter.noalias() += (p - cell.mean) * (p - cell.mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter / (n - 1));
  const Eigen::Vector3d values = eig.eigenvalues();  // ascending
  const double floor = std::max(options.min_variance, options.min_eigenvalue_ratio * values(2));
  const Eigen::Vector3d clamped = values.cwiseMax(floor);
  const Eigen::Matrix3d& V = eig.eigenvectors();
  cell.covariance = V * clamped.asDiagonal() * V.transpose();
  cell.information = V * clamped.cwiseInverse().asDiagonal() * V.transpose();
  return cell;
}

SuperpixelDepthGrouper::SuperpixelDepthGrouper(PinholeRadtanCamera camera, SuperpixelDepthOptions options)
    : camera_(std::move(camera)), options_(options) {
  if (options_.downscale < 1 || options_.num_superpixels < 1 || options_.num_levels < 1 ||
      options_.iterations < 1) {
    throw std::invalid_argument("superpixel depth: invalid options");
  }
  // The largest undistorted normalized coordinates of the image border.
  normalized_bound_.setZero();
  const int w = camera_.width(), h = camera_.height();
  for (int i = 0; i <= 32; ++i) {
    const double s = i / 32.0;
    for (const Vec2& px : {Vec2(s * (w - 1), 0), Vec2(s * (w - 1), h - 1), Vec2(0, s * (h - 1)), Vec2(w - 1, s * (h - 1))}) {
      normalized_bound_ = normalized_bound_.cwiseMax(camera_.undistort(px).cwiseAbs());
    }
  }
  normalized_bound_ *= kBoundMargin;
}

cv::Mat SuperpixelDepthGrouper::segment(const cv::Mat& image) {
  if (image.type() != CV_8UC1 || image.cols != camera_.width() || image.rows != camera_.height()) {
    throw std::invalid_argument("superpixel depth: the image must be 8-bit mono of the camera's size");
  }
  if (options_.downscale > 1) {
    cv::resize(image, small_, cv::Size(image.cols / options_.downscale, image.rows / options_.downscale), 0, 0,
               cv::INTER_AREA);
  } else {
    small_ = image;
  }
  if (seeds_.empty() || small_.cols != seeds_width_ || small_.rows != seeds_height_) {
    seeds_ = cv::ximgproc::createSuperpixelSEEDS(small_.cols, small_.rows, 1, options_.num_superpixels,
                                                 options_.num_levels, options_.prior, options_.histogram_bins);
    seeds_width_ = small_.cols;
    seeds_height_ = small_.rows;
  }
  seeds_->iterate(small_, options_.iterations);
  cv::Mat labels;
  seeds_->getLabels(labels);  // SEEDS' own buffer, which its next iterate() overwrites
  return labels.clone();
}

SuperpixelDepthMap SuperpixelDepthGrouper::compute(const cv::Mat& image, const Eigen::Isometry3d& T_cam_points,
                                                   const Eigen::Matrix3Xd& points) {
  return group(segment(image), T_cam_points, points);
}

SuperpixelDepthMap SuperpixelDepthGrouper::group(const cv::Mat& labels, const Eigen::Isometry3d& T_cam_points,
                                                 const Eigen::Matrix3Xd& points) const {
  if (labels.type() != CV_32SC1 || labels.cols != camera_.width() / options_.downscale ||
      labels.rows != camera_.height() / options_.downscale) {
    throw std::invalid_argument("superpixel depth: labels must be CV_32S of the reduced image size");
  }
  SuperpixelDepthMap map;
  map.labels = labels;
  map.downscale = options_.downscale;
  double max_label = -1.0;
  cv::minMaxLoc(labels, nullptr, &max_label);
  map.num_superpixels = static_cast<int>(max_label) + 1;
  map.point_labels.assign(static_cast<size_t>(points.cols()), -1);
  std::vector<std::vector<Eigen::Vector3d>> groups(static_cast<size_t>(map.num_superpixels));
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const Eigen::Vector3d p = points.col(i);
    if (!p.allFinite()) continue;
    const Eigen::Vector3d pc = T_cam_points * p;
    if (!(pc.z() >= options_.min_depth && pc.z() <= options_.max_depth)) continue;
    if (std::abs(pc.x() / pc.z()) > normalized_bound_.x() || std::abs(pc.y() / pc.z()) > normalized_bound_.y()) {
      continue;
    }
    const int label = map.labelAt(camera_.project(pc));
    if (label < 0) continue;
    map.point_labels[static_cast<size_t>(i)] = label;
    groups[static_cast<size_t>(label)].push_back(p);
  }
  map.cell_of_label.assign(groups.size(), -1);
  for (size_t label = 0; label < groups.size(); ++label) {
    std::optional<NdtCell> cell = fitNdtCell(groups[label], options_);
    if (!cell) continue;
    cell->superpixel = static_cast<int>(label);
    map.cell_of_label[label] = static_cast<int>(map.cells.size());
    map.cells.push_back(*cell);
  }
  return map;
}

}  // namespace lviq
