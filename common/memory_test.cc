#include "common/memory.h"

#include <cstdlib>
#include <thread>

#include <gtest/gtest.h>

namespace lrod {
namespace {

TEST(LimitMallocArenas, OnePerCoreUnlessTheEnvironmentSaysOtherwise) {
#if defined(__GLIBC__)
  ASSERT_EQ(unsetenv("MALLOC_ARENA_MAX"), 0);
  const std::optional<int> cap = LimitMallocArenas();
  ASSERT_TRUE(cap.has_value());
  EXPECT_EQ(*cap, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));

  ASSERT_EQ(setenv("MALLOC_ARENA_MAX", "3", 1), 0);
  EXPECT_EQ(LimitMallocArenas(), std::nullopt);  // the user's setting stands: nothing changed
  unsetenv("MALLOC_ARENA_MAX");
#else
  EXPECT_EQ(LimitMallocArenas(), std::nullopt);
#endif
}

}  // namespace
}  // namespace lrod
