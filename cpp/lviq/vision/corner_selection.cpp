#include "lviq/vision/corner_selection.hpp"

#include <algorithm>
#include <limits>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace lviq {
namespace {

// A FAST score reads the image up to 3 px from its pixel and the non-maximum suppression
// compares it with its 8 neighbours' scores: nothing farther than this (in x and in y) from a
// pixel changes whether it is a corner, or its score.
constexpr int kFastReach = 4;
// New corners come from a first FAST pass at this multiple of the threshold, which finds far
// fewer corners; a grid cell whose strong corners run out is searched again at the threshold.
constexpr int kFirstPassFactor = 4;

// The image where `free` reaches (within kFastReach), one grey level elsewhere: FAST rejects
// the filled pixels at once and finds the image's own corners, with their scores, at every
// free pixel.
cv::Mat searchedImage(const cv::Mat& image, const cv::Mat& free) {
  cv::Mat near_free;
  cv::dilate(free, near_free,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * kFastReach + 1, 2 * kFastReach + 1)));
  cv::Mat searched(image.size(), CV_8UC1, cv::Scalar(0));
  image.copyTo(searched, near_free);
  return searched;
}

// Appends the FAST corners (non-maximum suppressed) of `searched` at the free pixels of `area`
// whose response is in [min_response, max_response). FAST runs on `area` widened by kFastReach,
// so these are the whole image's corners there.
void appendFastCorners(const cv::Mat& searched, const cv::Mat& free, const cv::Rect& area, int threshold,
                       float min_response, float max_response, std::vector<cv::KeyPoint>& out) {
  const cv::Rect roi = cv::Rect(area.x - kFastReach, area.y - kFastReach, area.width + 2 * kFastReach,
                                area.height + 2 * kFastReach) &
                       cv::Rect(0, 0, searched.cols, searched.rows);
  std::vector<cv::KeyPoint> found;
  cv::FAST(searched(roi), found, threshold, true);
  for (cv::KeyPoint& c : found) {
    c.pt.x += static_cast<float>(roi.x);
    c.pt.y += static_cast<float>(roi.y);
    const cv::Point pixel(cvRound(c.pt.x), cvRound(c.pt.y));
    if (area.contains(pixel) && free.at<uint8_t>(pixel) != 0 && c.response >= min_response &&
        c.response < max_response) {
      out.push_back(c);
    }
  }
}

}  // namespace

std::vector<cv::Point2f> selectNewCorners(const cv::Mat& image, const std::vector<cv::Point2f>& tracked, int wanted,
                                          int min_distance, int fast_threshold, int grid_cols, int grid_rows) {
  if (wanted <= 0) return {};
  cv::Mat free(image.rows, image.cols, CV_8UC1, cv::Scalar(255));
  for (const cv::Point2f& p : tracked) {
    cv::circle(free, cv::Point(cvRound(p.x), cvRound(p.y)), min_distance, cv::Scalar(0), cv::FILLED);
  }
  // A corner near a tracked feature is never taken: those are not searched for.
  const cv::Mat searched = searchedImage(image, free);
  const int cols = grid_cols, rows = grid_rows;
  const auto cellOf = [&](const cv::Point2f& p) {
    const int cx = std::min(cols - 1, static_cast<int>(p.x * cols / image.cols));
    const int cy = std::min(rows - 1, static_cast<int>(p.y * rows / image.rows));
    return static_cast<size_t>(cy * cols + cx);
  };
  // The cells take their corners strongest first (ties by position, for determinism). Each cell
  // is a heap of the corners of the first pass, whose scores are at least `split`; only when
  // those run out are its weaker ones (threshold to split) found and heaped. A cell gives up
  // its strongest corners in the same order as from one pass at the threshold, sorted.
  const auto weaker = [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
    if (a.response != b.response) return a.response < b.response;
    if (a.pt.y != b.pt.y) return a.pt.y > b.pt.y;
    return a.pt.x > b.pt.x;
  };
  const int threshold = std::max(0, fast_threshold);
  const int first_threshold = std::min(255, kFirstPassFactor * threshold);
  const bool one_pass = first_threshold <= threshold;
  const float unbounded = std::numeric_limits<float>::infinity();
  // A score is at least the threshold it was found at; 2 more keep clear of how FAST rounds it.
  const float split = one_pass ? -unbounded : static_cast<float>(first_threshold + 2);
  std::vector<cv::KeyPoint> strong;
  appendFastCorners(searched, free, cv::Rect(0, 0, image.cols, image.rows), first_threshold, split, unbounded, strong);
  std::vector<std::vector<cv::KeyPoint>> cells(static_cast<size_t>(cols * rows));
  std::vector<uint8_t> searched_weak(cells.size(), one_pass);
  for (const cv::KeyPoint& c : strong) cells[cellOf(c.pt)].push_back(c);
  for (auto& cell : cells) std::make_heap(cell.begin(), cell.end(), weaker);
  const auto searchWeak = [&](size_t k) {
    searched_weak[k] = 1;
    const int cx = static_cast<int>(k) % cols, cy = static_cast<int>(k) / cols;
    const int x0 = cx * image.cols / cols, y0 = cy * image.rows / rows;
    const int x1 = ((cx + 1) * image.cols + cols - 1) / cols, y1 = ((cy + 1) * image.rows + rows - 1) / rows;
    std::vector<cv::KeyPoint> weak;
    appendFastCorners(searched, free, cv::Rect(x0, y0, x1 - x0, y1 - y0), threshold, -unbounded, split, weak);
    for (const cv::KeyPoint& c : weak) {
      if (cellOf(c.pt) == k) cells[k].push_back(c);
    }
    std::make_heap(cells[k].begin(), cells[k].end(), weaker);
  };
  // Round robin over the cells: each takes its best free corner in turn.
  std::vector<cv::Point2f> taken;
  bool progress = true;
  while (wanted > 0 && progress) {
    progress = false;
    for (size_t k = 0; k < cells.size() && wanted > 0; ++k) {
      auto& cell = cells[k];
      for (;;) {
        if (cell.empty() && !searched_weak[k]) searchWeak(k);
        if (cell.empty()) break;
        std::pop_heap(cell.begin(), cell.end(), weaker);
        const cv::KeyPoint c = cell.back();
        cell.pop_back();
        const cv::Point pixel(cvRound(c.pt.x), cvRound(c.pt.y));
        if (free.at<uint8_t>(pixel) == 0) continue;
        cv::circle(free, pixel, min_distance, cv::Scalar(0), cv::FILLED);
        taken.push_back(c.pt);
        --wanted;
        progress = true;
        break;
      }
    }
  }
  return taken;
}

}  // namespace lviq
