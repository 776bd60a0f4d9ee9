#include "lviq/threading/chunk_pool.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "lviq/threading/thread_name.hpp"

namespace lviq {

ChunkPool::ChunkPool(int helpers, const std::string& name) {
  if (helpers < 0) throw std::invalid_argument("ChunkPool: helpers must be >= 0");
  threads_.reserve(helpers);
  for (int i = 0; i < helpers; ++i) {
    threads_.emplace_back([this, name] {
      nameThisThread(name);
      helperLoop();
    });
  }
}

ChunkPool::~ChunkPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
}

void ChunkPool::drain() noexcept {
  while (true) {
    const std::size_t begin = next_.fetch_add(chunk_, std::memory_order_relaxed);
    if (begin >= n_) return;
    try {
      (*body_)(begin, std::min(begin + chunk_, n_));
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
  }
}

void ChunkPool::run(std::size_t n, std::size_t chunk, const Body& body) {
  if (n == 0) return;
  chunk = std::max<std::size_t>(chunk, 1);
  std::lock_guard<std::mutex> serial(run_mutex_);
  if (threads_.empty() || n <= chunk) {
    body(0, n);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    body_ = &body;
    n_ = n;
    chunk_ = chunk;
    next_.store(0, std::memory_order_relaxed);
    open_ = true;
    ++generation_;
  }
  wake_.notify_all();
  drain();
  {
    // Close the run (a helper waking later finds it closed and goes back to sleep), then wait
    // only for the helpers already inside it: their chunks are begun, the rest were ours.
    std::unique_lock<std::mutex> lock(mutex_);
    open_ = false;
    done_.wait(lock, [this] { return in_flight_ == 0; });
    body_ = nullptr;
  }
  std::exception_ptr error;
  {
    std::lock_guard<std::mutex> lock(error_mutex_);
    error = std::exchange(error_, nullptr);
  }
  if (error) std::rethrow_exception(error);
}

void ChunkPool::helperLoop() {
  std::uint64_t seen = 0;
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    wake_.wait(lock, [&] { return stop_ || (open_ && generation_ != seen); });
    if (stop_) return;
    seen = generation_;
    ++in_flight_;
    lock.unlock();
    drain();
    lock.lock();
    if (--in_flight_ == 0) done_.notify_all();
  }
}

}  // namespace lviq
