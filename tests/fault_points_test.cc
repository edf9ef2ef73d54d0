// `lrod run` killed at each fault point (common/fault_point.h) between two durable steps of its
// in-process coordinator, then run again on the same data directory: the job resumes and ends
// with the objects of an uninterrupted run (DESIGN.md §5). Deterministic, unlike a kill -9 timed
// on a log line: the process dies exactly where the point is.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/fault_point.h"
#include "coordinator/records.h"
#include "coordinator/store_layout.h"
#include "proto/lrod.pb.h"
#include "storage/store.h"
#include "tests/support/child_process.h"
#include "tests/support/run_command.h"

namespace lrod {
namespace {

using testing::LrodBinary;
using testing::RunCommand;
namespace fs = std::filesystem;

// Two sequences (77 kept frames, 2 tasks), 24 objects, about 4 s.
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

// What the killed runs left in the store: job 1, its tasks in id order, the stream.
struct Stored {
  std::optional<v1::JobRecord> job;
  std::vector<v1::TaskRecord> tasks;
  std::optional<v1::StreamRecord> stream;
  int Tasks(v1::TaskState state) const {
    return static_cast<int>(std::count_if(tasks.begin(), tasks.end(),
                                          [&](const v1::TaskRecord& t) { return t.state() == state; }));
  }
};

Stored ReadStore(const fs::path& data_dir, const std::string& stream) {
  Stored out;
  absl::StatusOr<std::unique_ptr<storage::Store>> store = coordinator::OpenDataDir(data_dir.string(), true);
  EXPECT_TRUE(store.ok()) << store.status();
  if (!store.ok()) return out;
  auto job = coordinator::ReadRecord<v1::JobRecord>(**store, storage::Table::kJobs, coordinator::keys::Job(1));
  EXPECT_TRUE(job.ok()) << job.status();
  if (job.ok()) out.job = *job;
  auto stream_record =
      coordinator::ReadRecord<v1::StreamRecord>(**store, storage::Table::kStreams, coordinator::keys::Stream(stream));
  EXPECT_TRUE(stream_record.ok()) << stream_record.status();
  if (stream_record.ok()) out.stream = *stream_record;
  const absl::Status scanned =
      (*store)->Scan(storage::Table::kTasks, "", "", [&](std::string_view key, std::string_view value) {
        auto task = coordinator::ParseRecord<v1::TaskRecord>(value, "tasks", key);
        EXPECT_TRUE(task.ok()) << task.status();
        if (task.ok()) out.tasks.push_back(*task);
        return task.ok();
      });
  EXPECT_TRUE(scanned.ok()) << scanned;
  return out;
}

struct FaultCase {
  std::string name;
  // One `lrod run` killed at each of these (LROD_FAULT_POINT values), one after the other.
  std::vector<std::string> kills;
  // What the store holds after the last kill: the window the case is about.
  std::function<void(const Stored&)> expect_stored;
  // The last kill came after the job's objects were stored: the next run is a new job.
  bool job_done_at_kill = false;
};

void PrintTo(const FaultCase& c, std::ostream* os) { *os << c.name; }

// The stream has 77 kept frames: ingest commits after kept frames 16, 32 and 48; the 51st
// closes the first sequence (50 frames) and is committed at once (commit 4); then frame 67
// (5) and the end of the ingest, which closes the second sequence (6). Its job follows the
// ingest: it takes each closed sequence's task after the commit that stored it.
const std::vector<FaultCase>& Cases() {
  using v1::TASK_STATE_DONE, v1::TASK_STATE_LEASED, v1::TASK_STATE_QUEUED;
  static const std::vector<FaultCase> cases = {
      // The store holds what the second commit wrote, not the third.
      {"IngestBeforeWrite", {"ingest.before_write:3"},
       [](const Stored& s) {
         ASSERT_TRUE(s.stream.has_value());
         EXPECT_EQ(s.stream->sequencer().frames_kept(), 32u);
         EXPECT_EQ(s.stream->sequences_closed(), 0u);
         EXPECT_TRUE(s.tasks.empty());
       }},
      // The first sequence is stored, and its job has no task for it.
      {"IngestStoredClosingASequence", {"ingest.stored:4"},
       [](const Stored& s) {
         ASSERT_TRUE(s.stream.has_value());
         EXPECT_EQ(s.stream->sequences_closed(), 1u);
         EXPECT_TRUE(s.tasks.empty());
         EXPECT_EQ(s.job->awaiting_streams_size(), 1);
       }},
      // The ingest is stored as finished, and its job still awaits it, with one task of two.
      {"IngestStoredAtItsEnd", {"ingest.stored:6"},
       [](const Stored& s) {
         ASSERT_TRUE(s.stream.has_value());
         EXPECT_EQ(s.stream->ingests_finished(), 1u);
         EXPECT_EQ(s.stream->sequences_closed(), 2u);
         EXPECT_EQ(s.tasks.size(), 1u);
         EXPECT_EQ(s.job->awaiting_streams_size(), 1);
       }},
      {"SubmitStored", {"submit.stored"},
       [](const Stored& s) {
         EXPECT_EQ(s.job->state(), v1::JOB_STATE_QUEUED);
         EXPECT_FALSE(s.stream.has_value()) << "the ingest had begun";
       }},
      // The first sequence's task, stored and not yet queued.
      {"FollowStored", {"follow.stored"},
       [](const Stored& s) {
         ASSERT_EQ(s.tasks.size(), 1u);
         EXPECT_EQ(s.Tasks(TASK_STATE_QUEUED), 1);
         EXPECT_EQ(s.job->awaiting_streams_size(), 1);
       }},
      // The second sequence's task, with the job no longer awaiting the stream.
      {"FollowStoredAtTheIngestsEnd", {"follow.stored:2"},
       [](const Stored& s) {
         ASSERT_EQ(s.tasks.size(), 2u);
         EXPECT_EQ(s.tasks[1].state(), TASK_STATE_QUEUED);
         EXPECT_EQ(s.job->awaiting_streams_size(), 0);
       }},
      {"LeaseStored", {"lease.stored:2"},
       [](const Stored& s) {
         ASSERT_EQ(s.tasks.size(), 2u);
         EXPECT_EQ(s.tasks[1].state(), TASK_STATE_LEASED);
         EXPECT_EQ(s.tasks[1].epoch(), 1u);
       }},
      {"CompleteTaskBeforeWrite", {"complete_task.before_write"},
       [](const Stored& s) { EXPECT_EQ(s.Tasks(TASK_STATE_DONE), 0); }},
      {"CompleteTaskStored", {"complete_task.stored"}, [](const Stored& s) { EXPECT_EQ(s.Tasks(TASK_STATE_DONE), 1); }},
      // The last task stored, the job still RUNNING: the killed run never scheduled its global
      // step, so the next one must (the store cannot tell this window from global.before_write's;
      // the log can: "global step begins" comes after the point).
      {"LastCompleteTaskStored", {"complete_task.stored:2"},
       [](const Stored& s) {
         EXPECT_EQ(s.tasks.size(), 2u);
         EXPECT_EQ(s.Tasks(TASK_STATE_DONE), 2);
         EXPECT_EQ(s.job->state(), v1::JOB_STATE_RUNNING);
       }},
      // The lease the first crash left is queued again, under a new epoch, by the second run,
      // which dies there.
      {"RecoverRequeued", {"lease.stored:2", "recover.requeued"},
       [](const Stored& s) {
         ASSERT_EQ(s.tasks.size(), 2u);
         EXPECT_EQ(s.Tasks(TASK_STATE_LEASED), 0);
         EXPECT_EQ(s.tasks[1].state(), TASK_STATE_QUEUED);
         EXPECT_EQ(s.tasks[1].epoch(), 2u);
       }},
      // Killed twice at the same step: the second run finishes the other task and dies.
      {"CompleteTaskStoredTwice", {"complete_task.stored", "complete_task.stored"},
       [](const Stored& s) { EXPECT_EQ(s.Tasks(TASK_STATE_DONE), 2); }},
      {"GlobalBeforeWrite", {"global.before_write"},
       [](const Stored& s) {
         EXPECT_EQ(s.Tasks(TASK_STATE_DONE), 2);
         EXPECT_EQ(s.job->state(), v1::JOB_STATE_RUNNING);
         EXPECT_EQ(s.job->objects(), 0u);
       }},
      {"GlobalStored", {"global.stored"},
       [](const Stored& s) { EXPECT_EQ(s.job->state(), v1::JOB_STATE_SUCCEEDED); },
       /*job_done_at_kill=*/true},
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
    stream_ = new std::string(nlohmann::json::parse(run.out)["stream"]);
    clean_ = new nlohmann::json(Objects(dir));
    ASSERT_FALSE(clean_->empty());
    fs::remove_all(dir);
  }
  static void TearDownTestSuite() {
    delete clean_;
    delete stream_;
  }
  static nlohmann::json* clean_;
  static std::string* stream_;
};
nlohmann::json* FaultPointTest::clean_ = nullptr;
std::string* FaultPointTest::stream_ = nullptr;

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
  }
  const Stored stored = ReadStore(dir, *stream_);
  ASSERT_TRUE(stored.job.has_value());
  c.expect_stored(stored);
  const auto next = RunCommand(LrodBinary() + " run '" + kStream + "' --json --data-dir " + dir.string());
  ASSERT_EQ(next.exit_code, 0) << next.err;
  if (c.job_done_at_kill) {
    // Job 1 finished before the kill, with the objects of an uninterrupted run; the next run
    // is a second job on the stored frames, as after any run, and adds the same objects.
    EXPECT_EQ(nlohmann::json::parse(next.out)["job_id"], 2);
    const nlohmann::json objects = Objects(dir);
    ASSERT_EQ(objects.size(), 2 * clean_->size());
    const size_t n = clean_->size();
    EXPECT_EQ(nlohmann::json(std::vector<nlohmann::json>(objects.begin(), objects.begin() + n)), *clean_);
    // Job 2's objects are job 1's under the next ids.
    for (size_t k = 0; k < n; ++k) {
      nlohmann::json second = objects[n + k], first = (*clean_)[k];
      EXPECT_EQ(second["job_id"], 2);
      EXPECT_EQ(second["id"].get<uint64_t>(), first["id"].get<uint64_t>() + n);
      for (const char* renumbered : {"id", "job_id", "ply"}) {
        second.erase(renumbered);
        first.erase(renumbered);
      }
      EXPECT_EQ(second, first) << k;
    }
  } else {
    EXPECT_EQ(nlohmann::json::parse(next.out)["job_id"], 1) << "the interrupted job, not a new one";
    EXPECT_NE(next.err.find("resuming job 1"), std::string::npos) << next.err;
    EXPECT_EQ(Objects(dir), *clean_);
  }
  fs::remove_all(dir);
  fs::remove(log);
}

INSTANTIATE_TEST_SUITE_P(EveryPoint, FaultPointTest, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<FaultCase>& info) { return info.param.name; });

// Every point of the list is killed at in some case above, or in the cluster tests: none is
// left untested.
TEST(FaultPoints, EachIsKilledAtInSomeCase) {
  std::set<std::string> tested;
  for (const FaultCase& c : Cases()) {
    for (const std::string& spec : c.kills) tested.insert(spec.substr(0, spec.find(':')));
  }
  // Leases expire only in a cluster: tests/cluster_test.cc kills its coordinator there.
  const std::string cluster_test = testing::ReadWholeFile(fs::path(LROD_SOURCE_DIR) / "tests" / "cluster_test.cc");
  ASSERT_NE(cluster_test.find("coordinator.Start(\"expire.stored\")"), std::string::npos);
  tested.insert("expire.stored");
  for (std::string_view p : fault::kPoints) EXPECT_EQ(tested.count(std::string(p)), 1u) << p;
}

}  // namespace
}  // namespace lrod
