// BackgroundWorker: jobs run one at a time on one thread, in the order submitted, while the
// caller goes on; wait() returns when all are done and rethrows a job's exception; the
// destructor runs what is still queued. The workers' threads carry their names.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "lviq/threading/background_worker.hpp"
#include "lviq/threading/chunk_pool.hpp"
#include "lviq/threading/thread_name.hpp"

namespace lviq {
namespace {

TEST(BackgroundWorker, RunsTheJobsInOrderOnOneThreadWithoutBlockingTheCaller) {
  std::mutex m;
  std::condition_variable cv;
  bool released = false;
  std::vector<int> order;
  std::set<std::thread::id> threads;
  BackgroundWorker worker;
  // The first job holds the thread until the caller has queued all the others: submit must
  // return while a job runs (it would deadlock otherwise).
  worker.submit([&] {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return released; });
    order.push_back(0);
    threads.insert(std::this_thread::get_id());
  });
  for (int i = 1; i < 50; ++i) {
    worker.submit([&, i] {
      std::lock_guard<std::mutex> lock(m);
      order.push_back(i);
      threads.insert(std::this_thread::get_id());
    });
  }
  EXPECT_TRUE(worker.busy());
  {
    std::lock_guard<std::mutex> lock(m);
    released = true;
  }
  cv.notify_all();
  worker.wait();
  EXPECT_FALSE(worker.busy());
  ASSERT_EQ(order.size(), 50u);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(order[i], i);
  EXPECT_EQ(threads.size(), 1u);
  EXPECT_EQ(threads.count(std::this_thread::get_id()), 0u);
}

TEST(BackgroundWorker, WaitRethrowsTheFirstFailureAndTheLaterJobsStillRun) {
  BackgroundWorker worker;
  std::atomic<int> ran{0};
  worker.submit([] { throw std::runtime_error("first"); });
  worker.submit([] { throw std::runtime_error("second"); });
  worker.submit([&] { ++ran; });
  try {
    worker.wait();
    FAIL() << "wait() did not rethrow";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "first");
  }
  EXPECT_EQ(ran.load(), 1);
  EXPECT_NO_THROW(worker.wait());  // reported once
}

TEST(BackgroundWorker, TheDestructorRunsTheQueuedJobs) {
  std::atomic<int> ran{0};
  {
    BackgroundWorker worker;
    for (int i = 0; i < 20; ++i) {
      worker.submit([&] {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        ++ran;
      });
    }
  }
  EXPECT_EQ(ran.load(), 20);
}

TEST(ThreadName, TheWorkersThreadsCarryTheirNames) {
#if defined(__linux__)
  std::string seen;
  {
    BackgroundWorker worker("lviq-test-job");
    worker.submit([&] { seen = thisThreadName(); });
    worker.wait();
  }
  EXPECT_EQ(seen, "lviq-test-job");
  const std::string original = thisThreadName();
  nameThisThread("lviq-test-main");
  EXPECT_EQ(thisThreadName(), "lviq-test-main");
  std::mutex m;
  std::condition_variable cv;
  std::set<std::string> names;
  ChunkPool pool(1, "lviq-test-chunks");
  // Two chunks, each held until both threads have taken one, so that the helper runs one.
  pool.run(2, 1, [&](std::size_t, std::size_t) {
    std::unique_lock<std::mutex> lock(m);
    names.insert(thisThreadName());
    cv.notify_all();
    cv.wait_for(lock, std::chrono::seconds(10), [&] { return names.size() >= 2; });
  });
  EXPECT_EQ(names.count("lviq-test-chunk"), 1u) << "15 characters are kept";
  EXPECT_EQ(names.count("lviq-test-main"), 1u);
  nameThisThread(original);
#else
  GTEST_SKIP() << "thread names are set on Linux only";
#endif
}

}  // namespace
}  // namespace lviq
