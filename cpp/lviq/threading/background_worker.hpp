#pragma once
// One thread that runs jobs off the caller's path, one at a time, in the order they were
// submitted; `wait` returns once every job submitted is done (and is the point where their
// writes become visible). One long-lived thread rather than one per job: a thread per job
// costs its creation, a fresh stack to fault in, and the thread-local buffers of the
// libraries the job calls (OpenCV's among them), on every job.
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace lviq {

class BackgroundWorker {
 public:
  /// `name`: the thread's name for the operating system (nameThisThread).
  explicit BackgroundWorker(const std::string& name = "lviq-worker");
  /// Runs the jobs still queued, then stops the thread.
  ~BackgroundWorker();
  BackgroundWorker(const BackgroundWorker&) = delete;
  BackgroundWorker& operator=(const BackgroundWorker&) = delete;
  /// Queues `job` behind the jobs submitted before it; returns at once.
  void submit(std::function<void()> job);
  /// Returns once every job submitted is done; rethrows the first exception a job threw since
  /// the last wait (the jobs after it still ran).
  void wait();
  bool busy() const;

 private:
  void loop();
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool running_ = false;
  bool stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace lviq
