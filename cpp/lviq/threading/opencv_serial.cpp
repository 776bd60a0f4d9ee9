#include "lviq/threading/opencv_serial.hpp"

#include <opencv2/core/utility.hpp>

namespace lviq {

void runOpenCvSerially(const std::function<void()>& fn) {
  // OpenCV clears its nesting flag when the body throws and lets the exception through.
  cv::parallel_for_(cv::Range(0, 1), [&](const cv::Range&) { fn(); });
}

}  // namespace lviq
