#pragma once
// LiDAR depth for visual features (Sec. III-C-4, Fig. 8 c-f): the LiDAR points of the recent
// scans are projected into the left image, grouped by the SEEDS superpixel they fall in, and
// every group with enough points becomes a 3D-NDT cell (mean, covariance). A tracked feature
// inside such a superpixel is tied to that cell by the depth-consistency factor (eqs. 15-16).
//
// Frames: the points come in any frame F (the world, for VIKO: LIKO's registered scans) with
// the pose T_cam_F of the left camera at the image time; the NDT cells are expressed in F.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/ximgproc/seeds.hpp>
#include <optional>
#include <vector>

#include "lviq/vision/camera_model.hpp"

namespace lviq {

struct SuperpixelDepthOptions {
  int num_superpixels = 200;  ///< SEEDS target (the algorithm may return fewer)
  int num_levels = 4;         ///< SEEDS block levels
  int prior = 2;              ///< SEEDS 3x3 shape smoothing
  int histogram_bins = 5;
  int iterations = 2;   ///< SEEDS pixel-level iterations: few, to stay within the frame budget
  int downscale = 2;    ///< SEEDS runs on the image shrunk by this integer factor
  int min_points = 6;   ///< points a superpixel needs to get an NDT cell
  double min_depth = 0.3;   ///< m, in the camera
  double max_depth = 60.0;  ///< m
  /// A plane's covariance is singular across it: eigenvalues are raised to at least this
  /// fraction of the largest one and to min_variance, so the cell stays invertible.
  double min_eigenvalue_ratio = 0.01;
  double min_variance = 1e-4;  ///< m²
};

/// One 3D-NDT cell: the normal distribution of the points of one superpixel, in frame F.
struct NdtCell {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();   ///< regularised
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();  ///< covariance⁻¹
  int superpixel = -1;
  int num_points = 0;
};

struct SuperpixelDepthMap {
  cv::Mat labels;  ///< CV_32S superpixel label per pixel of the reduced image
  int downscale = 1;
  int num_superpixels = 0;
  std::vector<int> point_labels;  ///< per input point: its superpixel, -1 when not in the image
  std::vector<NdtCell> cells;
  std::vector<int> cell_of_label;  ///< superpixel label -> index into cells, -1 without a cell

  /// Superpixel under a full-resolution pixel, -1 outside the image.
  int labelAt(const Vec2& pixel) const;
  /// NDT cell under a full-resolution pixel (index into cells), -1 when there is none.
  int cellAt(const Vec2& pixel) const;
};

class SuperpixelDepthGrouper {
 public:
  explicit SuperpixelDepthGrouper(PinholeRadtanCamera camera, SuperpixelDepthOptions options = {});

  /// The labels step: SEEDS labels of an 8-bit mono image of the camera's size, at the reduced
  /// resolution, in a buffer of the caller's (the next call does not overwrite it). It uses this
  /// object's SEEDS: one thread at a time. A segmentation does not depend on the earlier ones
  /// (SEEDS starts again from its grid at every image), so two groupers of the same options give
  /// the same labels, and labels can be computed ahead, on another thread (VikoModule::track).
  cv::Mat segment(const cv::Mat& image);
  /// Both steps: segments the image and builds the NDT cells from the points (3xN, frame F).
  SuperpixelDepthMap compute(const cv::Mat& image, const Eigen::Isometry3d& T_cam_points,
                             const Eigen::Matrix3Xd& points);
  /// The grouping step, with labels from segment() (or any CV_32S map of the reduced size):
  /// projects the points, groups them by label and fits the NDT cells. Const: it reads only
  /// the camera and the options, so it may run while another thread segments.
  SuperpixelDepthMap group(const cv::Mat& labels, const Eigen::Isometry3d& T_cam_points,
                           const Eigen::Matrix3Xd& points) const;

  const PinholeRadtanCamera& camera() const { return camera_; }
  const SuperpixelDepthOptions& options() const { return options_; }

 private:
  PinholeRadtanCamera camera_;
  SuperpixelDepthOptions options_;
  Eigen::Vector2d normalized_bound_;  // |x/z|, |y/z| inside which the distortion is trusted
  cv::Ptr<cv::ximgproc::SuperpixelSEEDS> seeds_;
  cv::Mat small_;
  int seeds_width_ = 0, seeds_height_ = 0;
};

/// The NDT (mean, regularised sample covariance) of a set of points; nothing when the set
/// has fewer than options.min_points points.
std::optional<NdtCell> fitNdtCell(const std::vector<Eigen::Vector3d>& points, const SuperpixelDepthOptions& options);

}  // namespace lviq
