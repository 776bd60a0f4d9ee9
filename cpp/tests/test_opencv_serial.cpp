#include <gtest/gtest.h>

#include <mutex>
#include <opencv2/core/utility.hpp>
#include <stdexcept>
#include <thread>
#include <vector>

#include "lviq/threading/opencv_serial.hpp"

namespace lviq {
namespace {

// The chunks an OpenCV parallel loop over [0, n) ran in, and on which threads.
struct LoopRecord {
  std::mutex m;
  std::vector<cv::Range> ranges;
  std::vector<std::thread::id> threads;
};

void recordLoop(int n, LoopRecord* r) {
  cv::parallel_for_(
      cv::Range(0, n),
      [r](const cv::Range& range) {
        std::lock_guard<std::mutex> lock(r->m);
        r->ranges.push_back(range);
        r->threads.push_back(std::this_thread::get_id());
      },
      n);
}

TEST(OpenCvSerial, ParallelLoopsInsideRunOnTheCallingThreadInOneChunk) {
  LoopRecord inside;
  runOpenCvSerially([&] { recordLoop(1000, &inside); });
  ASSERT_EQ(inside.ranges.size(), 1u);
  EXPECT_EQ(inside.ranges[0].start, 0);
  EXPECT_EQ(inside.ranges[0].end, 1000);
  EXPECT_EQ(inside.threads[0], std::this_thread::get_id());
  if (cv::getNumThreads() > 1) {  // outside, the same loop is OpenCV's to split again
    LoopRecord outside;
    recordLoop(1000, &outside);
    EXPECT_GT(outside.ranges.size(), 1u);
  }
}

TEST(OpenCvSerial, AnExceptionComesThroughAndLaterLoopsAreParallelAgain) {
  EXPECT_THROW(runOpenCvSerially([] { throw std::runtime_error("inside"); }), std::runtime_error);
  LoopRecord after;
  runOpenCvSerially([&] { recordLoop(10, &after); });  // the nesting flag was cleared: still one chunk inside
  EXPECT_EQ(after.ranges.size(), 1u);
  if (cv::getNumThreads() > 1) {
    LoopRecord outside;
    recordLoop(1000, &outside);
    EXPECT_GT(outside.ranges.size(), 1u);
  }
}

}  // namespace
}  // namespace lviq
