#pragma once
// Persistent helper threads that share a loop over [0, n) with the calling thread, in chunks
// taken from one atomic counter. The caller works too and never waits for a helper that has
// not started: on a busy machine (a reader thread, the map's background job) a descheduled
// helper simply takes fewer chunks, and the caller waits at most for the chunks already
// begun. Which thread runs a chunk varies; a body that writes only its own indices gives the
// same result whatever the number of helpers or the timing.
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace lviq {

class ChunkPool {
 public:
  using Body = std::function<void(std::size_t begin, std::size_t end)>;
  /// `helpers` threads beside the caller (0: everything runs on the caller), named `name` for
  /// the operating system (nameThisThread).
  explicit ChunkPool(int helpers, const std::string& name = "lviq-chunks");
  ~ChunkPool();
  ChunkPool(const ChunkPool&) = delete;
  ChunkPool& operator=(const ChunkPool&) = delete;

  /// Calls body(begin, end) on disjoint chunks of at most `chunk` indices covering [0, n),
  /// returns when all are done. Runs from several threads are serialised. The first exception
  /// a body throws is rethrown here (the other chunks still run).
  void run(std::size_t n, std::size_t chunk, const Body& body);
  int helpers() const { return static_cast<int>(threads_.size()); }

 private:
  void helperLoop();
  void drain() noexcept;  ///< takes chunks until none is left

  std::mutex run_mutex_;  ///< one run at a time
  std::mutex mutex_;      ///< guards the fields below down to stop_
  std::condition_variable wake_, done_;
  std::uint64_t generation_ = 0;
  bool open_ = false;     ///< helpers may still join the current run
  int in_flight_ = 0;     ///< helpers inside the current run
  bool stop_ = false;
  const Body* body_ = nullptr;
  std::size_t n_ = 0, chunk_ = 1;
  std::atomic<std::size_t> next_{0};
  std::mutex error_mutex_;
  std::exception_ptr error_;
  std::vector<std::thread> threads_;
};

}  // namespace lviq
