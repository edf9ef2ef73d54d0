#include "common/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <vector>

namespace lrod {
namespace {

TEST(ParallelFor, CallsEveryIndexOnceWhateverTheThreadCount) {
  for (unsigned threads : {0u, 1u, 3u, 16u}) {
    std::vector<std::atomic<int>> calls(1000);
    ParallelFor(calls.size(), threads, [&](size_t i) { calls[i].fetch_add(1); });
    for (size_t i = 0; i < calls.size(); ++i) ASSERT_EQ(calls[i].load(), 1) << "index " << i << ", threads " << threads;
  }
  int none = 0;
  ParallelFor(0, 4, [&](size_t) { ++none; });
  EXPECT_EQ(none, 0);
}

TEST(ResolveThreads, ZeroMeansEveryCore) {
  EXPECT_EQ(ResolveThreads(3), 3u);
  EXPECT_GE(ResolveThreads(0), 1u);
}

}  // namespace
}  // namespace lrod
