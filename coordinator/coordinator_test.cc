// The coordinator's logic on the in-memory store with a fake clock: ingest into sequences,
// idempotent re-ingest and resume, leases, expiry, epochs, the retry budget, duplicate commits,
// and recovery after a restart.

#include "coordinator/coordinator.h"

#include <functional>
#include <random>
#include <utility>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "coordinator/records.h"
#include "coordinator/service.h"
#include "discovery/global_step.h"
#include "proto/convert.h"

namespace lrod::coordinator {
namespace {

using ::testing::HasSubstr;

constexpr int kWidth = 8;
constexpr int kHeight = 6;

v1::IngestHeader Header(const std::string& stream = "s") {
  v1::IngestHeader h;
  h.set_stream(stream);
  CameraIntrinsics k;
  k.width = kWidth;
  k.height = kHeight;
  k.fx = k.fy = 10.0;
  k.cx = 3.5;
  k.cy = 2.5;
  wire::ToProto(k, h.mutable_intrinsics());
  return h;
}

std::string Png(const cv::Mat& image) {
  std::vector<uchar> bytes;
  cv::imencode(".png", image, bytes);
  return std::string(bytes.begin(), bytes.end());
}

// Frame i of a straight drive at 0.3 m/s, 22 fps; images on every frame when `images`.
v1::FrameData DriveFrame(uint64_t i, bool images = true) {
  v1::FrameData f;
  f.set_index(i);
  f.set_timestamp(i / 22.0);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation().z() = 0.3 * i / 22.0;
  wire::ToProto(pose, f.mutable_pose());
  f.set_source("frame-" + std::to_string(i));
  if (images) {
    f.set_color(Png(cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar(10, 20, 30))));
    f.set_depth(Png(cv::Mat(kHeight, kWidth, CV_16UC1, cv::Scalar(5000))));
    f.set_depth_scale(5000.0);
  }
  return f;
}

class CoordinatorTest : public ::testing::Test {
 protected:
  void SetUp() override { Reopen(); }

  void Reopen() {
    coordinator_.reset();
    CoordinatorOptions options;
    options.background_threads = false;
    options.lease_ms = 1000;
    options.default_max_attempts = 3;
    auto c = Coordinator::Open(store_.get(), &clock_, options);
    ASSERT_TRUE(c.ok()) << c.status();
    coordinator_ = std::move(*c);
  }

  absl::StatusOr<v1::IngestReply> IngestFrames(uint64_t begin, uint64_t end, const std::string& stream = "s") {
    return IngestInto(*coordinator_, begin, end, stream);
  }

  // Sends frames [begin, end) of the drive to `c` as `stream` and finishes the ingest; with
  // `abandon`, abandons it instead, as a client that could not read the rest (an empty reply).
  static absl::StatusOr<v1::IngestReply> IngestInto(Coordinator& c, uint64_t begin, uint64_t end,
                                                    const std::string& stream = "s", bool abandon = false) {
    auto session = c.StartIngest(Header(stream));
    if (!session.ok()) return session.status();
    for (uint64_t i = begin; i < end; ++i) {
      absl::Status added = (*session)->Add(DriveFrame(i));
      if (!added.ok()) return added;
    }
    if (!abandon) return (*session)->Finish();
    if (absl::Status abandoned = (*session)->Abandon(); !abandoned.ok()) return abandoned;
    return v1::IngestReply{};
  }

  std::vector<v1::SequenceRecord> Sequences(const std::string& stream = "s") {
    std::vector<v1::SequenceRecord> out;
    EXPECT_TRUE(store_
                    ->ScanPrefix(storage::Table::kSequences, keys::SequencePrefix(stream),
                                 [&](std::string_view, std::string_view v) {
                                   v1::SequenceRecord r;
                                   r.ParseFromArray(v.data(), static_cast<int>(v.size()));
                                   out.push_back(r);
                                   return true;
                                 })
                    .ok());
    return out;
  }

  // Stream `a`'s stored sequences equal stream `b`'s, but for the stream's name.
  void ExpectSameSequences(const std::string& a, const std::string& b) {
    auto got = Sequences(a);
    const auto want = Sequences(b);
    ASSERT_EQ(got.size(), want.size());
    for (size_t i = 0; i < got.size(); ++i) {
      got[i].set_stream(b);
      EXPECT_EQ(got[i].SerializeAsString(), want[i].SerializeAsString()) << "sequence " << i;
    }
  }

  // A coordinator like Reopen's over another store (e.g. one that fails writes).
  std::unique_ptr<Coordinator> OpenOver(storage::Store* store) {
    CoordinatorOptions options;
    options.background_threads = false;
    auto c = Coordinator::Open(store, &clock_, options);
    EXPECT_TRUE(c.ok()) << c.status();
    return c.ok() ? std::move(*c) : nullptr;
  }

  v1::WorkerIdentity Register() {
    auto reply = coordinator_->RegisterWorker({});
    EXPECT_TRUE(reply.ok());
    v1::WorkerIdentity w;
    w.set_worker_id(reply->worker_id());
    w.set_incarnation(reply->incarnation());
    return w;
  }

  uint64_t Submit(uint32_t max_attempts = 0) {
    v1::SubmitJobRequest request;
    request.add_streams("s");
    request.set_max_attempts(max_attempts);
    auto id = coordinator_->SubmitJob(request);
    EXPECT_TRUE(id.ok()) << id.status();
    return id.ok() ? *id : 0;
  }

  v1::CompleteTaskRequest Commit(const v1::WorkerIdentity& w, uint64_t task, uint64_t epoch) {
    v1::CompleteTaskRequest r;
    *r.mutable_worker() = w;
    r.mutable_lease()->set_task_id(task);
    r.mutable_lease()->set_epoch(epoch);
    r.mutable_result()->set_candidates(7);
    r.mutable_result()->set_local_seconds(2.0);
    r.mutable_result()->set_csg_seconds(0.5);
    return r;
  }

  // Leases and completes every task of the queue; the first task's result carries `partials`.
  void CompleteAllTasks(const v1::WorkerIdentity& w, const std::vector<v1::PartialModelData>& partials = {}) {
    bool first = true;
    for (;;) {
      auto lease = coordinator_->LeaseTask(w);
      ASSERT_TRUE(lease.ok());
      if (!lease->has_task()) break;
      v1::CompleteTaskRequest commit = Commit(w, lease->task().task_id(), lease->task().epoch());
      if (first) {
        for (const auto& pm : partials) *commit.mutable_result()->add_partial_models() = pm;
      }
      first = false;
      ASSERT_TRUE(coordinator_->CompleteTask(commit).ok());
    }
  }

  std::unique_ptr<storage::Store> store_ = storage::NewMemoryStore();
  FakeClock clock_;
  std::unique_ptr<Coordinator> coordinator_;
};

TEST_F(CoordinatorTest, IngestStoresKeptFramesBySequence) {
  // 0.3 m/s at 22 fps: a frame is kept every 6th frame (6 x 13.6 mm > 80 mm), 50 per sequence.
  auto reply = IngestFrames(0, 700);
  ASSERT_TRUE(reply.ok()) << reply.status();
  EXPECT_EQ(reply->frames_received(), 700u);
  EXPECT_EQ(reply->frames_durable(), 700u);
  EXPECT_EQ(reply->frames_duplicate(), 0u);
  const std::vector<v1::SequenceRecord> seqs = Sequences();
  ASSERT_EQ(seqs.size(), reply->sequences_closed());
  uint64_t kept = 0;
  for (const auto& s : seqs) {
    EXPECT_TRUE(s.closed());
    EXPECT_LE(s.frames(), 50u);
    EXPECT_EQ(static_cast<uint64_t>(s.frame_indices_size()), s.frames());
    kept += s.frames();
  }
  EXPECT_EQ(kept, reply->frames_kept());
  EXPECT_EQ(seqs.front().frames(), 50u);
}

TEST_F(CoordinatorTest, ReingestIsANoOp) {
  ASSERT_TRUE(IngestFrames(0, 300).ok());
  const auto before = Sequences();
  auto again = IngestFrames(0, 300);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->frames_duplicate(), 300u);
  EXPECT_EQ(again->frames_kept(), 0u);
  EXPECT_EQ(again->frames_durable(), 300u);
  const auto after = Sequences();
  ASSERT_EQ(after.size(), before.size());
  for (size_t i = 0; i < after.size(); ++i) EXPECT_EQ(after[i].SerializeAsString(), before[i].SerializeAsString());
}

// An ingest that broke off and is sent again from the start gives the sequences of an
// uninterrupted one, also across a coordinator restart.
TEST_F(CoordinatorTest, ResumedIngestEqualsUninterrupted) {
  ASSERT_TRUE(IngestFrames(0, 400, "whole").ok());
  {
    auto session = coordinator_->StartIngest(Header("cut"));
    ASSERT_TRUE(session.ok());
    for (uint64_t i = 0; i < 173; ++i) ASSERT_TRUE((*session)->Add(DriveFrame(i)).ok());
    ASSERT_TRUE((*session)->Abandon().ok());
  }
  Reopen();
  auto resumed = IngestFrames(0, 400, "cut");
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->frames_duplicate(), 173u);
  ExpectSameSequences("cut", "whole");
}

TEST_F(CoordinatorTest, KeptFrameWithoutImagesIsRefusedNamingIt) {
  auto session = coordinator_->StartIngest(Header());
  ASSERT_TRUE(session.ok());
  ASSERT_TRUE((*session)->Add(DriveFrame(0, /*images=*/false)).ok() == false);
  auto again = coordinator_->StartIngest(Header());
  EXPECT_EQ(again.status().code(), absl::StatusCode::kFailedPrecondition);  // still ingesting
  session->reset();
  auto fresh = coordinator_->StartIngest(Header());
  ASSERT_TRUE(fresh.ok());
  absl::Status s = (*fresh)->Add(DriveFrame(0, false));
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("frame 0 (frame-0)"));
  EXPECT_THAT(std::string(s.message()), HasSubstr("without images"));
}

TEST_F(CoordinatorTest, WrongImageSizeIsRefused) {
  auto session = coordinator_->StartIngest(Header());
  ASSERT_TRUE(session.ok());
  v1::FrameData f = DriveFrame(0);
  f.set_color(Png(cv::Mat(kHeight + 1, kWidth, CV_8UC3, cv::Scalar(0, 0, 0))));
  absl::Status s = (*session)->Add(f);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("8x7"));
}

// Raw frames are vetted by their byte counts: a whole frame is stored, a short one refused
// with DecodeFrame's message, naming the frame.
// A store whose next `fail` writes fail (a full disk, an I/O error), over another store.
// A job over stream "s" that follows its ingest.
absl::StatusOr<uint64_t> SubmitFollowing(Coordinator& c) {
  v1::SubmitJobRequest request;
  request.add_streams("s");
  request.set_follow(true);
  return c.SubmitJob(request);
}

class FailingStore final : public storage::Store {
 public:
  explicit FailingStore(storage::Store* inner) : inner_(inner) {}
  absl::Status Write(const storage::WriteBatch& batch, const storage::WriteOptions& options) override {
    bool tasks = false;
    for (const auto& op : batch.ops()) tasks |= op.table == storage::Table::kTasks;
    if (fail > 0 || (fail_task_writes && tasks)) {
      if (fail > 0) --fail;
      return absl::UnavailableError("disk full (test)");
    }
    absl::Status written = inner_->Write(batch, options);
    if (after_write) std::exchange(after_write, nullptr)();
    return written;
  }
  absl::StatusOr<std::optional<std::string>> Get(storage::Table table, std::string_view key) const override {
    return inner_->Get(table, key);
  }
  absl::Status Scan(storage::Table table, std::string_view begin, std::string_view end,
                    const storage::ScanVisitor& visit) const override {
    return inner_->Scan(table, begin, end, visit);
  }
  absl::Status Flush() override { return inner_->Flush(); }
  int fail = 0;                   // fail the next `fail` writes
  bool fail_task_writes = false;  // fail every write that touches the tasks table
  std::function<void()> after_write;  // called once, after the next write reached the store

 private:
  storage::Store* inner_;
};

// An ingest whose durable write fails ends there: nothing later (Abandon) may store a stream
// record that counts the lost frames, so sending the stream again stores them and the
// sequences equal an uninterrupted ingest's.
TEST_F(CoordinatorTest, AFailedWriteLosesNoFrameOfAResentStream) {
  ASSERT_TRUE(IngestFrames(0, 400, "whole").ok());
  FailingStore failing(store_.get());
  coordinator_.reset();
  std::unique_ptr<Coordinator> c = OpenOver(&failing);
  ASSERT_NE(c, nullptr);
  {
    auto session = c->StartIngest(Header("cut"));
    ASSERT_TRUE(session.ok());
    absl::Status failed;
    for (uint64_t i = 0; i < 400 && failed.ok(); ++i) {
      if (i == 150) failing.fail = 1;  // the commit after frame 150 (16 kept frames) fails
      failed = (*session)->Add(DriveFrame(i));
    }
    EXPECT_EQ(failed.code(), absl::StatusCode::kUnavailable);
    EXPECT_THAT(std::string(failed.message()), HasSubstr("storing the ingest of stream 'cut' failed"));
    EXPECT_EQ((*session)->Abandon().code(), absl::StatusCode::kUnavailable);  // writes nothing
  }
  auto resent = IngestInto(*c, 0, 400, "cut");
  ASSERT_TRUE(resent.ok()) << resent.status();
  c.reset();
  Reopen();
  ExpectSameSequences("cut", "whole");
}

// The ingest stored a closed sequence but the following job's task for it could not be
// written (as after a crash between the two writes): the ingest goes on, the job keeps
// awaiting, and the coordinator's recovery gives the job its task.
TEST_F(CoordinatorTest, RecoveryGivesAFollowingJobTheTasksItMissed) {
  FailingStore failing(store_.get());
  coordinator_.reset();
  std::unique_ptr<Coordinator> c = OpenOver(&failing);
  ASSERT_NE(c, nullptr);
  auto job = SubmitFollowing(*c);
  ASSERT_TRUE(job.ok()) << job.status();
  failing.fail_task_writes = true;
  auto ingest = IngestInto(*c, 0, 400, "s", /*abandon=*/true);
  ASSERT_TRUE(ingest.ok()) << ingest.status();
  ASSERT_EQ(Sequences().front().closed(), true);
  EXPECT_EQ(c->GetJob(*job)->tasks_total(), 0u);
  EXPECT_THAT(c->GetJob(*job)->awaiting_streams(), ::testing::ElementsAre("s"));
  c.reset();
  Reopen();  // over the same store, every write working
  const v1::JobStatus recovered = *coordinator_->GetJob(*job);
  EXPECT_EQ(recovered.tasks_total(), 1u);
  EXPECT_EQ(recovered.tasks_queued(), 1u);
  EXPECT_THAT(recovered.awaiting_streams(), ::testing::ElementsAre("s"));
}

// A crash after an ingest's last write but before the following job heard of it (here: the
// job's write fails, then the coordinator restarts): recovery sees in the stream record that
// the ingest finished, so the job stops awaiting it and runs its global step.
TEST_F(CoordinatorTest, RecoveryEndsTheFollowingOfAnIngestThatFinishedBeforeTheCrash) {
  FailingStore failing(store_.get());
  coordinator_.reset();
  std::unique_ptr<Coordinator> c = OpenOver(&failing);
  ASSERT_NE(c, nullptr);
  auto job = SubmitFollowing(*c);
  ASSERT_TRUE(job.ok()) << job.status();
  failing.fail_task_writes = true;
  auto ingest = IngestInto(*c, 0, 400);
  ASSERT_TRUE(ingest.ok()) << ingest.status();
  EXPECT_THAT(c->GetJob(*job)->awaiting_streams(), ::testing::ElementsAre("s"));
  c.reset();
  Reopen();
  const size_t sequences = Sequences().size();
  ASSERT_GE(sequences, 2u);
  const v1::JobStatus recovered = *coordinator_->GetJob(*job);
  EXPECT_TRUE(recovered.awaiting_streams().empty());
  EXPECT_EQ(recovered.tasks_total(), sequences);
  CompleteAllTasks(Register());
  coordinator_->RunPendingGlobalSteps();
  EXPECT_EQ(coordinator_->GetJob(*job)->state(), v1::JOB_STATE_SUCCEEDED);
}

// ... but an ingest that finished before the job was submitted is not the one it awaits, also
// across a restart: it waits for the next ingest of the stream to finish.
TEST_F(CoordinatorTest, RecoveryKeepsAwaitingWhenTheStreamFinishedBeforeTheJob) {
  ASSERT_TRUE(IngestFrames(0, 400).ok());
  auto job = SubmitFollowing(*coordinator_);
  ASSERT_TRUE(job.ok()) << job.status();
  Reopen();
  EXPECT_THAT(coordinator_->GetJob(*job)->awaiting_streams(), ::testing::ElementsAre("s"));
  ASSERT_TRUE(IngestFrames(0, 400).ok());
  EXPECT_TRUE(coordinator_->GetJob(*job)->awaiting_streams().empty());
}

// A job submitted between an ingest's last write and the ingest telling its jobs (the write
// has landed, so the job's count includes that ingest) awaits the next ingest, as Recover
// would decide.
TEST_F(CoordinatorTest, AJobSubmittedAsAnIngestFinishesAwaitsTheNextOne) {
  FailingStore failing(store_.get());
  coordinator_.reset();
  std::unique_ptr<Coordinator> c = OpenOver(&failing);
  ASSERT_NE(c, nullptr);
  absl::StatusOr<uint64_t> job = absl::UnknownError("not submitted");
  {
    auto session = c->StartIngest(Header());
    ASSERT_TRUE(session.ok());
    for (uint64_t i = 0; i < 400; ++i) ASSERT_TRUE((*session)->Add(DriveFrame(i)).ok()) << i;
    failing.after_write = [&] { job = SubmitFollowing(*c); };
    ASSERT_TRUE((*session)->Finish().ok());
  }
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_THAT(c->GetJob(*job)->awaiting_streams(), ::testing::ElementsAre("s"));
  EXPECT_EQ(c->GetJob(*job)->tasks_total(), Sequences().size());
  c.reset();
  Reopen();
  EXPECT_THAT(coordinator_->GetJob(*job)->awaiting_streams(), ::testing::ElementsAre("s"));
  ASSERT_TRUE(IngestFrames(0, 400).ok());
  EXPECT_TRUE(coordinator_->GetJob(*job)->awaiting_streams().empty());
}

TEST_F(CoordinatorTest, RawFramesAreCheckedByTheirSizes) {
  auto session = coordinator_->StartIngest(Header());
  ASSERT_TRUE(session.ok());
  v1::FrameData f = DriveFrame(0);
  f.set_encoding(v1::IMAGE_ENCODING_RAW);
  f.set_color(std::string(kWidth * kHeight * 3, '\x7f'));
  f.set_depth(std::string(kWidth * kHeight * 2, '\x10'));
  EXPECT_TRUE((*session)->Add(f).ok());
  v1::FrameData short_depth = DriveFrame(1);
  short_depth.set_encoding(v1::IMAGE_ENCODING_RAW);
  short_depth.set_color(f.color());
  short_depth.set_depth(std::string(kWidth * kHeight * 2 - 1, '\x10'));
  // Frame 1 is kept only if it moved enough; the check applies to kept frames, so push the
  // camera far ahead.
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation().z() = 0.5;
  wire::ToProto(far, short_depth.mutable_pose());
  absl::Status s = (*session)->Add(short_depth);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(s.message()), HasSubstr("frame-1 (frame 1)"));
  EXPECT_THAT(std::string(s.message()), HasSubstr("FrameData.depth has 95 bytes, but raw 8x6 needs 96"));
}

TEST_F(CoordinatorTest, OtherMotionOptionsForAStoredStreamAreRefused) {
  ASSERT_TRUE(IngestFrames(0, 50).ok());
  v1::IngestHeader h = Header();
  h.set_motion_options_json(R"({"gamma_min": 0.1})");
  EXPECT_EQ(coordinator_->StartIngest(h).status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST_F(CoordinatorTest, ExpiredLeaseGoesBackAndItsEpochIsStale) {
  ASSERT_TRUE(IngestFrames(0, 120).ok());
  const uint64_t job = Submit();
  const v1::WorkerIdentity a = Register(), b = Register();
  auto first = coordinator_->LeaseTask(a);
  ASSERT_TRUE(first.ok() && first->has_task());
  const v1::TaskAssignment task = first->task();
  EXPECT_EQ(task.epoch(), 1u);
  clock_.AdvanceMs(1001);
  coordinator_->ExpireLeases();
  // Job has 2 or 3 tasks; lease until we get the expired one back.
  v1::TaskAssignment again;
  for (;;) {
    auto r = coordinator_->LeaseTask(b);
    ASSERT_TRUE(r.ok() && r->has_task());
    if (r->task().task_id() == task.task_id()) {
      again = r->task();
      break;
    }
  }
  EXPECT_EQ(again.epoch(), 2u);
  auto stale = coordinator_->CompleteTask(Commit(a, task.task_id(), 1));
  EXPECT_EQ(stale.status().code(), absl::StatusCode::kAborted);
  EXPECT_THAT(std::string(stale.status().message()), HasSubstr("refused"));
  auto ok = coordinator_->CompleteTask(Commit(b, again.task_id(), 2));
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_FALSE(ok->duplicate());
  const v1::JobStatus s1 = *coordinator_->GetJob(job);
  auto dup = coordinator_->CompleteTask(Commit(b, again.task_id(), 2));
  ASSERT_TRUE(dup.ok());
  EXPECT_TRUE(dup->duplicate());
  const v1::JobStatus s2 = *coordinator_->GetJob(job);
  EXPECT_EQ(s2.candidates(), s1.candidates());
  EXPECT_EQ(s2.tasks_done(), s1.tasks_done());
  EXPECT_EQ(s1.candidates(), 7u);
  // The stage seconds are folded in once, the duplicate's dropped with it.
  EXPECT_EQ(s1.local_seconds(), 2.0);
  EXPECT_EQ(s1.local_csg_seconds(), 0.5);
  EXPECT_EQ(s2.local_csg_seconds(), 0.5);
}

TEST_F(CoordinatorTest, HeartbeatsKeepTheLease) {
  ASSERT_TRUE(IngestFrames(0, 60).ok());
  Submit();
  const v1::WorkerIdentity w = Register();
  auto lease = coordinator_->LeaseTask(w);
  ASSERT_TRUE(lease.ok() && lease->has_task());
  for (int i = 0; i < 5; ++i) {
    clock_.AdvanceMs(800);
    v1::HeartbeatRequest hb;
    *hb.mutable_worker() = w;
    hb.add_leases()->set_task_id(lease->task().task_id());
    hb.mutable_leases(0)->set_epoch(lease->task().epoch());
    auto reply = coordinator_->Heartbeat(hb);
    ASSERT_TRUE(reply.ok());
    EXPECT_EQ(reply->renewed_size(), 1);
    coordinator_->ExpireLeases();
  }
  EXPECT_TRUE(coordinator_->CompleteTask(Commit(w, lease->task().task_id(), lease->task().epoch())).ok());
}

TEST_F(CoordinatorTest, SpentRetryBudgetFailsTheJobNamingTheTask) {
  ASSERT_TRUE(IngestFrames(0, 60).ok());
  const uint64_t job = Submit(/*max_attempts=*/2);
  const v1::WorkerIdentity w = Register();
  uint64_t task_id = 0;
  for (int attempt = 0; attempt < 2; ++attempt) {
    auto lease = coordinator_->LeaseTask(w);
    ASSERT_TRUE(lease.ok() && lease->has_task());
    task_id = lease->task().task_id();
    v1::FailTaskRequest fail;
    *fail.mutable_worker() = w;
    fail.mutable_lease()->set_task_id(task_id);
    fail.mutable_lease()->set_epoch(lease->task().epoch());
    fail.set_error("disk on fire");
    fail.set_retryable(true);
    ASSERT_TRUE(coordinator_->FailTask(fail).ok());
  }
  const v1::JobStatus s = *coordinator_->GetJob(job);
  EXPECT_EQ(s.state(), v1::JOB_STATE_FAILED);
  EXPECT_THAT(s.error(), HasSubstr("task " + std::to_string(task_id)));
  EXPECT_THAT(s.error(), HasSubstr("2 attempts"));
  EXPECT_THAT(s.error(), HasSubstr("disk on fire"));
}

TEST_F(CoordinatorTest, RestartRequeuesLeasesUnderANewEpochAndForgetsWorkers) {
  ASSERT_TRUE(IngestFrames(0, 60).ok());
  const uint64_t job = Submit();
  const v1::WorkerIdentity w = Register();
  auto lease = coordinator_->LeaseTask(w);
  ASSERT_TRUE(lease.ok() && lease->has_task());
  Reopen();
  EXPECT_EQ(coordinator_->LeaseTask(w).status().code(), absl::StatusCode::kUnauthenticated);
  auto stale = coordinator_->CompleteTask(Commit(w, lease->task().task_id(), lease->task().epoch()));
  EXPECT_FALSE(stale.ok());
  const v1::WorkerIdentity again = Register();
  EXPECT_NE(again.incarnation(), w.incarnation());
  auto lease2 = coordinator_->LeaseTask(again);
  ASSERT_TRUE(lease2.ok() && lease2->has_task());
  EXPECT_EQ(lease2->task().task_id(), lease->task().task_id());
  EXPECT_EQ(lease2->task().epoch(), lease->task().epoch() + 2);  // +1 at restart, +1 leased
  EXPECT_EQ(coordinator_->GetJob(job)->state(), v1::JOB_STATE_RUNNING);
}

TEST_F(CoordinatorTest, JobWithEveryTaskDoneRunsTheGlobalStepAndSucceeds) {
  ASSERT_TRUE(IngestFrames(0, 120).ok());
  const uint64_t job = Submit();
  const v1::WorkerIdentity w = Register();
  for (;;) {
    auto lease = coordinator_->LeaseTask(w);
    ASSERT_TRUE(lease.ok());
    if (!lease->has_task()) break;
    ASSERT_TRUE(coordinator_->CompleteTask(Commit(w, lease->task().task_id(), lease->task().epoch())).ok());
  }
  coordinator_->RunPendingGlobalSteps();
  const v1::JobStatus s = *coordinator_->GetJob(job);
  EXPECT_EQ(s.state(), v1::JOB_STATE_SUCCEEDED) << s.error();
  EXPECT_EQ(s.tasks_done(), s.tasks_total());
  EXPECT_EQ(s.objects(), 0u);
  Reopen();
  EXPECT_EQ(coordinator_->GetJob(job)->state(), v1::JOB_STATE_SUCCEEDED);
}

// A following job takes each sequence as the ingest closes it, so a worker starts on it while
// the stream is still coming; it awaits the ingest's end before the global step, and it ends
// with the tasks a job submitted after the ingest would have had.
TEST_F(CoordinatorTest, FollowingJobTakesSequencesAsTheIngestClosesThem) {
  v1::SubmitJobRequest request;
  request.add_streams("s");
  request.set_follow(true);
  auto job = coordinator_->SubmitJob(request);  // before the stream exists
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(coordinator_->GetJob(*job)->tasks_total(), 0u);
  EXPECT_THAT(coordinator_->GetJob(*job)->awaiting_streams(), ::testing::ElementsAre("s"));
  const v1::WorkerIdentity w = Register();

  auto session = coordinator_->StartIngest(Header());
  ASSERT_TRUE(session.ok());
  // 0.3 m/s: a frame kept every 6th, 50 to a sequence, so frame 330 closes the first.
  for (uint64_t i = 0; i < 360; ++i) ASSERT_TRUE((*session)->Add(DriveFrame(i)).ok());
  auto during = coordinator_->GetJob(*job);
  ASSERT_EQ(during->tasks_total(), 1u);
  auto lease = coordinator_->LeaseTask(w);
  ASSERT_TRUE(lease.ok() && lease->has_task());
  EXPECT_EQ(lease->task().sequence_ids_size(), 1);
  ASSERT_TRUE(coordinator_->CompleteTask(Commit(w, lease->task().task_id(), lease->task().epoch())).ok());
  coordinator_->RunPendingGlobalSteps();
  EXPECT_EQ(coordinator_->GetJob(*job)->state(), v1::JOB_STATE_RUNNING);  // awaits the rest

  // A restart in the middle: the job still follows, and the resumed ingest finishes it.
  ASSERT_TRUE((*session)->Abandon().ok());
  session->reset();
  Reopen();
  EXPECT_THAT(coordinator_->GetJob(*job)->awaiting_streams(), ::testing::ElementsAre("s"));
  auto resumed = IngestFrames(0, 700);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  const v1::JobStatus after = *coordinator_->GetJob(*job);
  EXPECT_TRUE(after.awaiting_streams().empty());
  EXPECT_EQ(after.tasks_total(), Sequences().size());
  EXPECT_EQ(after.tasks_done(), 1u);
  const uint64_t plain = Submit();
  EXPECT_EQ(coordinator_->GetJob(plain)->tasks_total(), after.tasks_total());
  EXPECT_EQ(coordinator_->GetJob(plain)->frames(), after.frames());
  EXPECT_EQ(coordinator_->GetJob(plain)->sequences(), after.sequences());
  CompleteAllTasks(Register());
  coordinator_->RunPendingGlobalSteps();
  EXPECT_EQ(coordinator_->GetJob(*job)->state(), v1::JOB_STATE_SUCCEEDED) << coordinator_->GetJob(*job)->error();
  EXPECT_EQ(coordinator_->GetJob(plain)->state(), v1::JOB_STATE_SUCCEEDED);
}

// Following a stream whose sequences are all stored already (lrod run on a stream it ingested
// before): its tasks are those of the stored sequences, once, and re-sending the stream ends
// the following without adding any.
TEST_F(CoordinatorTest, FollowingAStoredStreamTakesItsSequencesOnce) {
  ASSERT_TRUE(IngestFrames(0, 700).ok());
  const size_t sequences = Sequences().size();
  auto job = SubmitFollowing(*coordinator_);
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(coordinator_->GetJob(*job)->tasks_total(), sequences);
  EXPECT_EQ(coordinator_->GetJob(*job)->tasks_queued(), sequences);
  auto again = IngestFrames(0, 700);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->frames_duplicate(), 700u);
  const v1::JobStatus s = *coordinator_->GetJob(*job);
  EXPECT_TRUE(s.awaiting_streams().empty());
  EXPECT_EQ(s.tasks_total(), sequences);
  EXPECT_EQ(s.tasks_queued(), sequences);
  CompleteAllTasks(Register());
  coordinator_->RunPendingGlobalSteps();
  const v1::JobStatus done = *coordinator_->GetJob(*job);
  EXPECT_EQ(done.state(), v1::JOB_STATE_SUCCEEDED) << done.error();
  EXPECT_EQ(done.tasks_done(), sequences);
}

// Through the gRPC service: an ingest that ends with the abandon marker (the client could not
// read the rest of its stream) stores its frames but leaves the following job waiting; one that
// closes normally ends the following.
TEST_F(CoordinatorTest, AbandonedIngestKeepsAFollowingJobWaiting) {
  auto job = SubmitFollowing(*coordinator_);
  ASSERT_TRUE(job.ok()) << job.status();
  auto server = StartServer(coordinator_.get(), "");
  ASSERT_TRUE(server.ok()) << server.status();
  auto stub = v1::Coordinator::NewStub(server->InProcessChannel());
  auto send = [&](uint64_t end, bool abandon) {
    grpc::ClientContext context;
    v1::IngestReply reply;
    auto writer = stub->Ingest(&context, &reply);
    v1::IngestRequest header;
    *header.mutable_header() = Header();
    EXPECT_TRUE(writer->Write(header));
    for (uint64_t i = 0; i < end; ++i) {
      v1::IngestRequest frame;
      *frame.mutable_frame() = DriveFrame(i);
      EXPECT_TRUE(writer->Write(frame));
    }
    if (abandon) {
      v1::IngestRequest marker;
      marker.set_abandon(true);
      EXPECT_TRUE(writer->Write(marker));
    }
    writer->WritesDone();
    return writer->Finish();
  };
  ASSERT_TRUE(send(400, /*abandon=*/true).ok());
  v1::JobStatus waiting = *coordinator_->GetJob(*job);
  EXPECT_THAT(waiting.awaiting_streams(), ::testing::ElementsAre("s"));
  EXPECT_EQ(waiting.tasks_total(), 1u);  // the sequence closed at frame 300; the next stays open
  ASSERT_TRUE(send(700, /*abandon=*/false).ok());
  const v1::JobStatus released = *coordinator_->GetJob(*job);
  EXPECT_TRUE(released.awaiting_streams().empty());
  EXPECT_EQ(released.tasks_total(), Sequences().size());
  server->Shutdown(1000);
}

// Cancelling a following job ends it for good: the leased task is lost (heartbeat) and its
// result refused, the rest of the ingest adds no tasks, and a restart neither queues nor
// follows again.
TEST_F(CoordinatorTest, ACancelledFollowingJobTakesNoMoreTasks) {
  auto job = SubmitFollowing(*coordinator_);
  ASSERT_TRUE(job.ok()) << job.status();
  const v1::WorkerIdentity w = Register();
  auto session = coordinator_->StartIngest(Header());
  ASSERT_TRUE(session.ok());
  for (uint64_t i = 0; i < 360; ++i) ASSERT_TRUE((*session)->Add(DriveFrame(i)).ok());
  auto lease = coordinator_->LeaseTask(w);
  ASSERT_TRUE(lease.ok() && lease->has_task());

  auto cancelled = coordinator_->CancelJob(*job);
  ASSERT_TRUE(cancelled.ok()) << cancelled.status();
  EXPECT_EQ(cancelled->state(), v1::JOB_STATE_CANCELLED);
  v1::HeartbeatRequest beat;
  *beat.mutable_worker() = w;
  v1::TaskLease held;
  held.set_task_id(lease->task().task_id());
  held.set_epoch(lease->task().epoch());
  *beat.add_leases() = held;
  EXPECT_EQ(coordinator_->Heartbeat(beat)->lost_size(), 1);
  auto refused = coordinator_->CompleteTask(Commit(w, lease->task().task_id(), lease->task().epoch()));
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kAborted);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("TASK_STATE_CANCELLED: result refused"));

  for (uint64_t i = 360; i < 700; ++i) ASSERT_TRUE((*session)->Add(DriveFrame(i)).ok());
  ASSERT_TRUE((*session)->Finish().ok());
  session->reset();
  ASSERT_GE(Sequences().size(), 2u);
  // Still cancelled, with its one task, and nothing for `worker` to lease.
  auto expect_cancelled = [&](const v1::WorkerIdentity& worker) {
    const v1::JobStatus s = *coordinator_->GetJob(*job);
    EXPECT_EQ(s.state(), v1::JOB_STATE_CANCELLED);
    EXPECT_EQ(s.tasks_total(), 1u);
    EXPECT_FALSE(coordinator_->LeaseTask(worker)->has_task());
  };
  expect_cancelled(w);
  auto again = coordinator_->CancelJob(*job);
  EXPECT_EQ(again.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(again.status().message()), HasSubstr("has already finished"));

  Reopen();
  coordinator_->RunPendingGlobalSteps();
  expect_cancelled(Register());  // the restart forgot the workers
  ASSERT_TRUE(IngestFrames(0, 700).ok());
  EXPECT_EQ(coordinator_->GetJob(*job)->tasks_total(), 1u);
}

// A job following two streams takes the tasks of each as its ingest closes them, and runs its
// global step only when both ingests have finished; its tasks equal a plain job's over both.
TEST_F(CoordinatorTest, AJobFollowingTwoStreamsAwaitsBoth) {
  v1::SubmitJobRequest request;
  request.add_streams("a");
  request.add_streams("b");
  request.set_follow(true);
  auto job = coordinator_->SubmitJob(request);
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_THAT(coordinator_->GetJob(*job)->awaiting_streams(), ::testing::ElementsAre("a", "b"));
  ASSERT_TRUE(IngestFrames(0, 700, "b").ok());
  const size_t b_sequences = Sequences("b").size();
  ASSERT_GE(b_sequences, 2u);
  v1::JobStatus half = *coordinator_->GetJob(*job);
  EXPECT_THAT(half.awaiting_streams(), ::testing::ElementsAre("a"));
  EXPECT_EQ(half.tasks_total(), b_sequences);
  CompleteAllTasks(Register());
  coordinator_->RunPendingGlobalSteps();
  EXPECT_EQ(coordinator_->GetJob(*job)->state(), v1::JOB_STATE_RUNNING);  // awaits "a"

  Reopen();  // the half-followed job survives a restart
  EXPECT_THAT(coordinator_->GetJob(*job)->awaiting_streams(), ::testing::ElementsAre("a"));
  ASSERT_TRUE(IngestFrames(0, 400, "a").ok());
  const v1::JobStatus both = *coordinator_->GetJob(*job);
  EXPECT_TRUE(both.awaiting_streams().empty());
  EXPECT_EQ(both.tasks_total(), b_sequences + Sequences("a").size());
  v1::SubmitJobRequest plain_request;
  plain_request.add_streams("a");
  plain_request.add_streams("b");
  auto plain = coordinator_->SubmitJob(plain_request);
  ASSERT_TRUE(plain.ok()) << plain.status();
  EXPECT_EQ(coordinator_->GetJob(*plain)->tasks_total(), both.tasks_total());
  EXPECT_EQ(coordinator_->GetJob(*plain)->frames(), both.frames());
  CompleteAllTasks(Register());
  coordinator_->RunPendingGlobalSteps();
  EXPECT_EQ(coordinator_->GetJob(*job)->state(), v1::JOB_STATE_SUCCEEDED) << coordinator_->GetJob(*job)->error();
}

TEST_F(CoordinatorTest, FollowNeedsASequencedExpression) {
  v1::SubmitJobRequest request;
  request.add_streams("s");
  request.set_follow(true);
  request.set_constraints("visual");
  auto job = coordinator_->SubmitJob(request);
  EXPECT_EQ(job.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(job.status().message()), HasSubstr("follow needs a sequenced local expression"));
}

// A partial model of a red box (top and two sides, 3 mm grid-ish) at `centre`, with the global
// step's descriptors, as a worker sends it.
v1::PartialModelData RedBoxPartialModel(uint64_t sequence, const Eigen::Vector3f& centre, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  const Eigen::Vector3f size(0.2f, 0.12f, 0.15f);
  discovery::PartialModel pm;
  pm.sequence_id = sequence;
  pm.id = sequence << 16;
  pm.candidate_ids = {sequence * 10, sequence * 10 + 1};
  pm.first_seen = sequence * 10.0;
  pm.last_seen = sequence * 10.0 + 1.0;
  for (int i = 0; i < 1500; ++i) {
    pm.model.points.push_back(centre + Eigen::Vector3f(u(rng) * size.x(), u(rng) * size.y(), size.z() / 2));
    pm.model.points.push_back(centre + Eigen::Vector3f(u(rng) * size.x(), -size.y() / 2, u(rng) * size.z()));
    pm.model.points.push_back(centre + Eigen::Vector3f(-size.x() / 2, u(rng) * size.y(), u(rng) * size.z()));
  }
  pm.model.colors.assign(pm.model.points.size(), {200, 30, 30});
  pm.descriptor = discovery::ModelAsCandidate(pm.model, pm.id);
  pm.descriptor.objectness = 0.9f;  // its candidates' mean
  discovery::ComputeFeatures(pm.descriptor, discovery::GlobalStepOptions{}.Features());
  v1::PartialModelData data;
  wire::ToProto(pm, &data);
  return data;
}

TEST_F(CoordinatorTest, PartialModelPointsAreStoredApartAndReadOneObjectAtATime) {
  for (const bool legacy : {false, true}) {
    SCOPED_TRACE(legacy ? "task results written with the points inside" : "points apart");
    store_ = storage::NewMemoryStore();
    Reopen();
    ASSERT_TRUE(IngestFrames(0, 120).ok());
    const uint64_t job = Submit();
    const v1::WorkerIdentity w = Register();
    // Two visits of one box, 5 mm apart (drift), both reported with the first task.
    std::vector<v1::PartialModelData> sent = {RedBoxPartialModel(1, {0, 0, 1}, 1),
                                              RedBoxPartialModel(2, {0.005f, 0, 1}, 2)};
    CompleteAllTasks(w, sent);
    // The task results hold the descriptors; the points are in partial_models.
    std::vector<std::string> result_keys;
    ASSERT_TRUE(store_->ScanPrefix(storage::Table::kTaskResults, keys::JobPrefix(job), [&](std::string_view key, std::string_view value) {
      v1::TaskResultRecord r;
      EXPECT_TRUE(r.ParseFromArray(value.data(), static_cast<int>(value.size())));
      for (const auto& pm : r.result().partial_models()) {
        EXPECT_TRUE(pm.model_stored_apart());
        EXPECT_TRUE(pm.model().points().empty());
        EXPECT_TRUE(pm.global_descriptor().points_world().empty());
      }
      if (r.result().partial_models_size() > 0) result_keys.emplace_back(key);
      return true;
    }).ok());
    ASSERT_EQ(result_keys.size(), 1u);
    for (const auto& pm : sent) {
      auto points = ReadRecord<v1::PointModelData>(*store_, storage::Table::kPartialModels, keys::PartialModel(job, pm.id()));
      ASSERT_TRUE(points.ok() && points->has_value());
      EXPECT_EQ((*points)->points(), pm.model().points());
    }
    if (legacy) {
      // As stored before the partial_models table: the points inside the task result.
      storage::WriteBatch rewrite;
      auto stored = ReadRecord<v1::TaskResultRecord>(*store_, storage::Table::kTaskResults, result_keys[0]);
      ASSERT_TRUE(stored.ok() && stored->has_value());
      v1::TaskResultRecord old = **stored;
      for (int i = 0; i < old.result().partial_models_size(); ++i) {
        v1::PartialModelData& pm = *old.mutable_result()->mutable_partial_models(i);
        *pm.mutable_model() = sent[i].model();
        pm.set_model_stored_apart(false);
        rewrite.Delete(storage::Table::kPartialModels, keys::PartialModel(job, pm.id()));
      }
      rewrite.Put(storage::Table::kTaskResults, result_keys[0], old.SerializeAsString());
      ASSERT_TRUE(store_->Write(rewrite).ok());
    }
    coordinator_->RunPendingGlobalSteps();
    const v1::JobStatus s = *coordinator_->GetJob(job);
    ASSERT_EQ(s.state(), v1::JOB_STATE_SUCCEEDED) << s.error();
    ASSERT_EQ(s.objects(), 1u);
    auto object = ReadRecord<v1::ObjectRecord>(*store_, storage::Table::kObjects, keys::Object(1));
    ASSERT_TRUE(object.ok() && object->has_value());
    EXPECT_EQ((*object)->partial_model_ids_size(), 2);
    EXPECT_EQ((*object)->candidate_ids_size(), 4);
    EXPECT_GT((*object)->summary().points(), 1000u);
    // A legacy record's points were moved to the table on the way.
    for (const auto& pm : sent) {
      auto points = ReadRecord<v1::PointModelData>(*store_, storage::Table::kPartialModels, keys::PartialModel(job, pm.id()));
      ASSERT_TRUE(points.ok() && points->has_value());
    }
  }
}

TEST_F(CoordinatorTest, MissingPartialModelPointsFailTheJobNamingThem) {
  ASSERT_TRUE(IngestFrames(0, 120).ok());
  const uint64_t job = Submit();
  const v1::WorkerIdentity w = Register();
  const v1::PartialModelData a = RedBoxPartialModel(1, {0, 0, 1}, 1);
  const v1::PartialModelData b = RedBoxPartialModel(2, {0.005f, 0, 1}, 2);
  CompleteAllTasks(w, {a, b});
  storage::WriteBatch lose;
  lose.Delete(storage::Table::kPartialModels, keys::PartialModel(job, b.id()));
  ASSERT_TRUE(store_->Write(lose).ok());
  coordinator_->RunPendingGlobalSteps();
  const v1::JobStatus s = *coordinator_->GetJob(job);
  EXPECT_EQ(s.state(), v1::JOB_STATE_FAILED);
  EXPECT_THAT(s.error(), HasSubstr("the points of partial model " + std::to_string(b.id()) + " are missing"));
}

TEST_F(CoordinatorTest, SubmitErrors) {
  v1::SubmitJobRequest r;
  EXPECT_EQ(coordinator_->SubmitJob(r).status().code(), absl::StatusCode::kInvalidArgument);
  r.add_streams("nope");
  EXPECT_EQ(coordinator_->SubmitJob(r).status().code(), absl::StatusCode::kNotFound);
  ASSERT_TRUE(IngestFrames(0, 60).ok());
  r.set_streams(0, "s");
  r.set_constraints("motion & nonsense");
  auto bad = coordinator_->SubmitJob(r);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("nonsense"));
}

}  // namespace
}  // namespace lrod::coordinator
