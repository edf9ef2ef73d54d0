#pragma once
// The coordinator's logic (DESIGN.md §3-§5), without the network: ingest with Θmotion / Θseq
// into stored sequences, jobs of one task per sequence, leases with deadlines and epochs, the
// retry budget, idempotent commits, the global step when a job's tasks are done, and queries.
// Every state change is written to the Store before it is acknowledged, and Open() rebuilds
// everything from the Store, so a coordinator killed at any instant carries on after a restart.
// coordinator/service.h puts gRPC in front of it; `lrod run` uses the same class in-process.
//
// Thread-safe: gRPC calls it from many threads.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "common/clock.h"
#include "proto/lrod.pb.h"
#include "storage/store.h"

namespace lrod::coordinator {

struct CoordinatorOptions {
  // How long a lease lasts without a heartbeat. Default 20000 ms. Must be > 0.
  int64_t lease_ms = 20000;
  // Retry budget per task when a job does not set one: expired leases plus failed attempts.
  // Default 3. Must be >= 1.
  uint32_t default_max_attempts = 3;
  // Frames per durable write during ingest (one WriteBatch, one fsync); a closed sequence is
  // written at once too. Default 16. >= 1.
  int ingest_batch_frames = 16;
  // What LeaseTask tells an idle worker to wait before asking again. Default 200 ms. >= 1.
  uint32_t idle_retry_ms = 200;
  // Run the lease reaper and the global step on background threads. Tests that drive the clock
  // by hand set this false and call ExpireLeases() / RunPendingGlobalSteps(). Default true.
  bool background_threads = true;

  absl::Status Validate() const;
};

class Coordinator {
 public:
  // Opens over `store` (not owned, outlives the coordinator) and rebuilds the queues and jobs
  // from it: leased tasks go back to the queue under a new epoch (their workers' leases are
  // stale), jobs whose tasks are all done get their global step.
  static absl::StatusOr<std::unique_ptr<Coordinator>> Open(storage::Store* store, const Clock* clock,
                                                           const CoordinatorOptions& options);
  ~Coordinator();
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  // ---- Ingest: one session per Ingest call.
  class IngestSession {
   public:
    virtual ~IngestSession() = default;
    // One frame. An error names the frame; frames before it stay stored.
    virtual absl::Status Add(const v1::FrameData& frame) = 0;
    // The client finished sending: closes the open sequence, makes everything durable.
    virtual absl::StatusOr<v1::IngestReply> Finish() = 0;
    // The call broke off (client gone, error): makes durable what was accepted and leaves the
    // open sequence open, so re-sending the stream resumes it.
    virtual absl::Status Abandon() = 0;
  };
  absl::StatusOr<std::unique_ptr<IngestSession>> StartIngest(const v1::IngestHeader& header);

  // ---- Jobs.
  absl::StatusOr<uint64_t> SubmitJob(const v1::SubmitJobRequest& request);
  absl::StatusOr<v1::JobStatus> GetJob(uint64_t job_id) const;
  // Blocks until the job's status differs from `*version` (0 = return at once) or timeout_ms
  // passed; sets *version to the returned status's version.
  absl::StatusOr<v1::JobStatus> WaitForJob(uint64_t job_id, uint64_t* version, int64_t timeout_ms) const;
  absl::StatusOr<v1::JobStatus> CancelJob(uint64_t job_id);
  std::vector<v1::JobStatus> ListJobs() const;

  // ---- Objects.
  absl::StatusOr<std::vector<v1::ObjectSummary>> ListObjects(const v1::ObjectFilter& filter) const;
  absl::StatusOr<v1::ObjectDetail> GetObject(uint64_t object_id) const;
  // The object's model as a binary PLY.
  absl::StatusOr<std::string> ExportObjectPly(uint64_t object_id) const;

  // ---- Workers.
  absl::StatusOr<v1::RegisterWorkerReply> RegisterWorker(const v1::RegisterWorkerRequest& request);
  absl::StatusOr<v1::LeaseTaskReply> LeaseTask(const v1::WorkerIdentity& worker);
  absl::StatusOr<v1::HeartbeatReply> Heartbeat(const v1::HeartbeatRequest& request);
  // Calls `send` with each kept frame of the leased task's sequence, in order, until it
  // returns false (the worker went away: CANCELLED).
  absl::Status ReadSequence(const v1::WorkerIdentity& worker, const v1::TaskLease& lease,
                            const std::function<bool(const v1::FrameData&)>& send) const;
  absl::StatusOr<v1::CompleteTaskReply> CompleteTask(const v1::CompleteTaskRequest& request);
  absl::Status FailTask(const v1::FailTaskRequest& request);

  // ---- Maintenance.
  // Returns tasks whose lease deadline passed to the queue (or fails them when their budget is
  // spent). The reaper thread calls it; tests call it after moving a fake clock.
  void ExpireLeases();
  // Runs the global step of every job whose tasks are all done (the background thread does
  // this by itself). Returns when none is pending.
  void RunPendingGlobalSteps();
  // SIGTERM: no new leases (LeaseTask answers FAILED_PRECONDITION); everything else keeps working.
  void StopLeasing();
  absl::Status Flush();

 private:
  struct JobState {
    v1::JobRecord record;
    std::vector<uint64_t> task_ids;   // ascending
    uint64_t version = 1;
    bool global_pending = false;
  };
  struct WorkerState {
    uint64_t incarnation = 0;
    std::string name;
  };
  class Ingest;

  Coordinator(storage::Store* store, const Clock* clock, const CoordinatorOptions& options);
  absl::Status Recover();
  v1::JobStatus StatusLocked(const JobState& job) const;
  absl::Status CheckWorkerLocked(const v1::WorkerIdentity& worker) const;
  // The task, if `lease` is its current lease held by `worker`; ABORTED otherwise.
  absl::StatusOr<v1::TaskRecord*> LeasedTaskLocked(const v1::WorkerIdentity& worker,
                                                   const v1::TaskLease& lease);
  // Records a failed attempt (expired lease or FailTask); fails the task and its job when the
  // budget is spent, else queues it again. Adds the writes to `batch`.
  void FailAttemptLocked(v1::TaskRecord& task, const std::string& error, bool retryable,
                         storage::WriteBatch& batch);
  void FailJobLocked(JobState& job, const std::string& error, storage::WriteBatch& batch);
  void PutTaskLocked(const v1::TaskRecord& task, storage::WriteBatch& batch) const;
  void PutJobLocked(JobState& job, storage::WriteBatch& batch);
  void PutMetaLocked(storage::WriteBatch& batch) const;
  void MaybeScheduleGlobalLocked(JobState& job);
  // A following job: a task for every closed sequence of `stream` (its `ordinal` in the job)
  // that none of its tasks, nor `created`, covers yet; written to `batch`, appended to `created`
  // (neither stored nor queued yet), counted in the job's record.
  absl::Status CoverClosedSequencesLocked(JobState& job, const std::string& stream, uint32_t ordinal,
                                          storage::WriteBatch& batch, std::vector<v1::TaskRecord>& created);
  // Tasks of `job` just written to the store: into its task list and the queue (moved out).
  void QueueStoredTasksLocked(JobState& job, std::vector<v1::TaskRecord>& created);
  // Stores and queues the tasks CoverClosedSequencesLocked finds; with `finished`, the job stops
  // awaiting `stream`. Nothing changes when the write fails.
  absl::Status FollowIngestLocked(JobState& job, const std::string& stream, bool finished);
  // StreamRecord.ingests_finished of `stream`; 0 when it is not stored yet.
  absl::StatusOr<uint64_t> IngestsFinished(const std::string& stream) const;
  // Whether an ingest whose finish made the stream's count `ingests_finished` is one the
  // following `job` awaits: one that finished after the job was submitted.
  static bool EndsAwaiting(const JobState& job, const std::string& stream, uint64_t ingests_finished);
  // An ingest of `stream` committed closed sequences or, with the stream's new count of finished
  // ingests, finished: the jobs following it. Their failures are logged, never the ingest's.
  void IngestCommitted(const std::string& stream, std::optional<uint64_t> ingests_finished);
  absl::Status RunGlobalStep(uint64_t job_id);
  void ReaperLoop();
  void GlobalLoop();

  storage::Store* const store_;
  const Clock* const clock_;
  const CoordinatorOptions options_;

  mutable std::mutex mu_;
  mutable std::condition_variable changed_;  // any job changed, a global step was queued
  v1::CoordinatorMeta meta_;
  std::map<uint64_t, JobState> jobs_;
  std::map<uint64_t, v1::TaskRecord> tasks_;
  std::deque<uint64_t> queue_;               // queued task ids, leased front first
  std::map<uint64_t, WorkerState> workers_;
  std::set<std::string> ingesting_;          // streams with an open Ingest call
  std::deque<uint64_t> global_queue_;        // jobs waiting for their global step
  bool leasing_ = true;
  bool stopping_ = false;

  std::mutex global_mu_;  // one global step at a time
  std::thread reaper_;
  std::thread global_thread_;
};

}  // namespace lrod::coordinator
