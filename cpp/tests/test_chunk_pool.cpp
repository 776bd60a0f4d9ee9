// ChunkPool: every index runs exactly once whatever the helpers, chunk size or timing (a
// helper that is slow or never scheduled only takes fewer chunks); exceptions reach the caller.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "lviq/threading/chunk_pool.hpp"

namespace lviq {
namespace {

TEST(ChunkPool, EveryIndexRunsOnceWhateverTheHelpersAndChunks) {
  for (int helpers : {0, 1, 3}) {
    ChunkPool pool(helpers);
    EXPECT_EQ(pool.helpers(), helpers);
    for (std::size_t n : {0u, 1u, 7u, 128u, 1000u, 4097u}) {
      for (std::size_t chunk : {0u, 1u, 64u, 5000u}) {
        std::vector<std::atomic<int>> hits(n);
        pool.run(n, chunk, [&](std::size_t b, std::size_t e) {
          ASSERT_LT(b, e);
          ASSERT_LE(e, n);
          for (std::size_t i = b; i < e; ++i) hits[i].fetch_add(1);
        });
        for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << helpers << " " << n << " " << chunk;
      }
    }
  }
}

TEST(ChunkPool, TheCallerDoesWhatAStalledHelperHasNotTaken) {
  // A helper that gets a chunk stalls in it (as if descheduled) until the caller has done every
  // other chunk: with a static split the caller would wait for the helper's share instead, and
  // the stall would time out.
  ChunkPool pool(1);
  const std::thread::id caller = std::this_thread::get_id();
  constexpr int kChunks = 40;
  for (int repeat = 0; repeat < 20; ++repeat) {
    std::vector<int> out(50 * kChunks, -1);
    std::atomic<int> by_caller{0};
    std::atomic<bool> timed_out{false};
    pool.run(out.size(), 50, [&](std::size_t b, std::size_t e) {
      if (std::this_thread::get_id() == caller) {
        by_caller.fetch_add(1);
      } else {
        const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        while (by_caller.load() < kChunks - 1 && !timed_out) {
          if (std::chrono::steady_clock::now() > give_up) timed_out = true;
          std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
      }
      for (std::size_t i = b; i < e; ++i) out[i] = static_cast<int>(3 * i + 1);
    });
    ASSERT_FALSE(timed_out) << "the caller waited for chunks the stalled helper had not begun";
    EXPECT_GE(by_caller.load(), kChunks - 1);
    for (std::size_t i = 0; i < out.size(); ++i) ASSERT_EQ(out[i], static_cast<int>(3 * i + 1));
  }
}

TEST(ChunkPool, RethrowsABodysExceptionAndStaysUsable) {
  ChunkPool pool(2);
  EXPECT_THROW(pool.run(1000, 10, [](std::size_t b, std::size_t) {
                 if (b == 500) throw std::runtime_error("chunk 50");
               }),
               std::runtime_error);
  std::atomic<std::size_t> sum{0};
  pool.run(1000, 10, [&](std::size_t b, std::size_t e) { sum += e - b; });
  EXPECT_EQ(sum.load(), 1000u);
  EXPECT_THROW(ChunkPool(-1), std::invalid_argument);
}

}  // namespace
}  // namespace lviq
