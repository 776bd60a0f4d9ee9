#pragma once
// Where the front end starts new tracks (Sec. III-C-3): FAST corners (non-maximum suppressed)
// spread over a grid, the strongest of each cell first, kept a minimum distance apart from the
// tracked features and from each other.
#include <opencv2/core.hpp>
#include <vector>

namespace lviq {

/// Up to `wanted` new corners of an 8-bit mono image, in the order taken: the grid cells
/// (grid_cols x grid_rows) take turns, each its strongest FAST corner (threshold fast_threshold,
/// ties by position) at least min_distance px from the `tracked` points and the corners taken
/// before. Only the corners that can be taken are searched for (corner_selection.cpp).
std::vector<cv::Point2f> selectNewCorners(const cv::Mat& image, const std::vector<cv::Point2f>& tracked, int wanted,
                                          int min_distance, int fast_threshold, int grid_cols, int grid_rows);

}  // namespace lviq
