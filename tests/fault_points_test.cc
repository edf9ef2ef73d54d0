// `lrod run` killed at each fault point (common/fault_point.h) between two durable steps of its
// in-process coordinator, then run again on the same data directory: the job resumes and ends
// with the objects of an uninterrupted run (DESIGN.md §5). Deterministic, unlike a kill -9 timed
// on a log line: the process dies exactly where the point is.

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/fault_point.h"
#include "tests/support/child_process.h"
#include "tests/support/run_command.h"

namespace lrod {
namespace {

using testing::LrodBinary;
using testing::RunCommand;
namespace fs = std::filesystem;

// Two sequences (77 kept frames, 6 ingest commits, 2 tasks), 24 objects, about 4 s.
constexpr char kStream[] = "sim:kitchen?minutes=0.4&seed=3";

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("lrod_fault_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir;
}

nlohmann::json Objects(const fs::path& data_dir) {
  const auto r = RunCommand(LrodBinary() + " objects list --json --data-dir " + data_dir.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out)["objects"];
}

struct FaultCase {
  std::string name;
  // One `lrod run` killed at each of these (LROD_FAULT_POINT values), one after the other.
  std::vector<std::string> kills;
  // What the last killed run had not done yet (its --verbose log must not hold it).
  std::string not_yet = "SUCCEEDED";
  // The last kill came after the job's objects were stored: nothing is left to resume.
  bool done_before_kill = false;
};

void PrintTo(const FaultCase& c, std::ostream* os) { *os << c.name; }

const std::vector<FaultCase>& Cases() {
  static const std::vector<FaultCase> cases = {
      {"IngestBeforeWrite", {"ingest.before_write:3"}},
      // The fourth commit is the one that stores the first closed sequence: the job that follows
      // the stream has not made its task.
      {"IngestStoredClosingASequence", {"ingest.stored:4"}, "more tasks from the ingest"},
      {"SubmitStored", {"submit.stored"}, "ingest finished"},
      // The first sequence's task stored by the job that follows the ingest, not yet queued.
      {"FollowStored", {"follow.stored"}, "leased to worker"},
      {"LeaseStored", {"lease.stored:2"}},
      {"CompleteTaskBeforeWrite", {"complete_task.before_write"}},
      {"CompleteTaskStored", {"complete_task.stored"}},
      // The last task stored: its job's global step was not scheduled.
      {"LastCompleteTaskStored", {"complete_task.stored:2"}, "global step begins"},
      // A lease left by the first crash is queued again by the second run, which dies there.
      {"RecoverRequeued", {"lease.stored:2", "recover.requeued"}},
      // Killed twice at the same step: the second run finishes the other task and dies.
      {"CompleteTaskStoredTwice", {"complete_task.stored", "complete_task.stored"}},
      {"GlobalBeforeWrite", {"global.before_write"}},
      {"GlobalStored", {"global.stored"}, "", /*done_before_kill=*/true},
  };
  return cases;
}

class FaultPointTest : public ::testing::TestWithParam<FaultCase> {
 protected:
  // The objects of an uninterrupted run, once per test process.
  static void SetUpTestSuite() {
    const fs::path dir = FreshDir("clean");
    const auto run = RunCommand(LrodBinary() + " run '" + kStream + "' --json --data-dir " + dir.string());
    ASSERT_EQ(run.exit_code, 0) << run.err;
    clean_ = new nlohmann::json(Objects(dir));
    ASSERT_FALSE(clean_->empty());
    fs::remove_all(dir);
  }
  static void TearDownTestSuite() { delete clean_; }
  static nlohmann::json* clean_;
};
nlohmann::json* FaultPointTest::clean_ = nullptr;

TEST_P(FaultPointTest, NextRunEndsWithTheObjectsOfAnUninterruptedOne) {
  const FaultCase& c = GetParam();
  const fs::path dir = FreshDir(c.name), log = FreshDir(c.name + ".log");
  for (const std::string& spec : c.kills) {
    fs::remove(log);
    testing::ChildProcess run;
    ASSERT_TRUE(run.Start({"/usr/bin/env", "LROD_FAULT_POINT=" + spec, LrodBinary(), "run", kStream, "--verbose",
                           "--data-dir", dir.string()},
                          log));
    const std::optional<int> status = run.Wait(std::chrono::seconds(120));
    ASSERT_TRUE(status.has_value()) << spec << ": still running\n" << run.Log();
    const std::string point = spec.substr(0, spec.find(':'));
    ASSERT_EQ(*status, 128 + SIGKILL) << spec << ": not killed at its fault point\n" << run.Log();
    EXPECT_NE(run.Log().find("lrod: fault point '" + point + "' reached"), std::string::npos) << run.Log();
    if (&spec == &c.kills.back() && !c.not_yet.empty()) {
      EXPECT_EQ(run.Log().find(c.not_yet), std::string::npos) << spec << ": killed after '" << c.not_yet << "'\n"
                                                              << run.Log();
    }
  }
  if (c.done_before_kill) {
    // The job was stored as finished: the killed run's objects are there, with nothing to resume.
    EXPECT_EQ(Objects(dir), *clean_);
  } else {
    const auto resumed = RunCommand(LrodBinary() + " run '" + kStream + "' --json --data-dir " + dir.string());
    ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
    EXPECT_EQ(nlohmann::json::parse(resumed.out)["job_id"], 1) << "the interrupted job, not a new one";
    EXPECT_NE(resumed.err.find("resuming job 1"), std::string::npos) << resumed.err;
    EXPECT_EQ(Objects(dir), *clean_);
  }
  fs::remove_all(dir);
  fs::remove(log);
}

INSTANTIATE_TEST_SUITE_P(EveryPoint, FaultPointTest, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<FaultCase>& info) { return info.param.name; });

// Every point of the list is killed at in some case above: none is left untested.
TEST(FaultPoints, EachIsKilledAtInSomeCase) {
  std::set<std::string> tested;
  for (const FaultCase& c : Cases()) {
    for (const std::string& spec : c.kills) tested.insert(spec.substr(0, spec.find(':')));
  }
  for (std::string_view p : fault::kPoints) EXPECT_EQ(tested.count(std::string(p)), 1u) << p;
}

}  // namespace
}  // namespace lrod
