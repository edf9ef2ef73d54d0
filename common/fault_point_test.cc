#include "common/fault_point.h"

#include <signal.h>

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace lrod::fault {
namespace {

TEST(FaultPoint, NamesAreUnique) {
  std::set<std::string_view> seen;
  for (std::string_view p : kPoints) EXPECT_TRUE(seen.insert(p).second) << p;
  EXPECT_TRUE(IsKnown("complete_task.stored"));
  EXPECT_FALSE(IsKnown("complete_task"));
}

TEST(FaultPoint, ArmRefusesWhatNamesNoPoint) {
  EXPECT_TRUE(Arm("").ok());
  const absl::Status unknown = Arm("complete.stored");
  EXPECT_EQ(unknown.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(unknown.message().find("LROD_FAULT_POINT=complete.stored"), std::string_view::npos) << unknown;
  EXPECT_NE(unknown.message().find("complete_task.stored"), std::string_view::npos) << "lists the points";
  for (const char* bad : {"lease.stored:0", "lease.stored:x", "lease.stored:", "lease.stored:2x"}) {
    const absl::Status s = Arm(bad);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(s.message().find("arrival count"), std::string_view::npos) << s;
  }
  EXPECT_EQ(Arm("lease.stored:3").ok(), LROD_FAULT_POINTS == 1);
  EXPECT_TRUE(Arm("").ok());
}

#if LROD_FAULT_POINTS
// The armed point kills on its N-th arrival, not before, and no other point does.
TEST(FaultPointDeathTest, KillsOnTheArmedArrival) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        if (!Arm("lease.stored:3").ok()) std::exit(1);
        LROD_FAULT_POINT("lease.stored");
        LROD_FAULT_POINT("complete_task.stored");
        LROD_FAULT_POINT("lease.stored");
        LROD_FAULT_POINT("complete_task.stored");
        LROD_FAULT_POINT("complete_task.stored");
        std::fprintf(stderr, "before the third\n");
        LROD_FAULT_POINT("lease.stored");
        std::fprintf(stderr, "after the third\n");
        std::exit(0);
      },
      ::testing::KilledBySignal(SIGKILL),
      "before the third\nlrod: fault point 'lease.stored' reached \\(arrival 3\\)");
}

TEST(FaultPointDeathTest, UnarmedPointsDoNothing) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        if (!Arm("").ok()) std::exit(1);
        for (int i = 0; i < 3; ++i) LROD_FAULT_POINT("lease.stored");
        std::exit(0);
      },
      ::testing::ExitedWithCode(0), "");
}
#else
TEST(FaultPoint, ThisBuildRefusesToArm) {
  const absl::Status s = Arm("lease.stored");
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("-DLROD_FAULT_POINTS=ON"), std::string_view::npos) << s;
}
#endif

}  // namespace
}  // namespace lrod::fault
