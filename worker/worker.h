#pragma once
// `lrod-worker`'s logic (DESIGN.md §3): register with the coordinator, lease a task, stream its
// sequence, run candidates and the local step (pipeline::FrameCandidates / RunSequence, the code
// `lrod run` runs), commit the partial models. A heartbeat thread keeps the leases alive. While
// the coordinator is away the worker retries with backoff, and registers again when the
// coordinator no longer knows it (after a restart). `lrod run` runs this class in-process.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "proto/lrod.grpc.pb.h"

namespace lrod::worker {

struct WorkerOptions {
  // Tasks processed at the same time, one thread each. Default 1. Must be >= 1.
  int threads = 1;
  // Name the coordinator logs. Default "" = host:pid.
  std::string name;
  // Heartbeat period; 0 = a third of the lease the coordinator grants. Default 0.
  int64_t heartbeat_ms = 0;
  // Longest wait between reconnection attempts while the coordinator is unreachable. Default 2000.
  int64_t max_backoff_ms = 2000;
  // Give up after the coordinator was unreachable this long; 0 = never. Default 0.
  int64_t give_up_after_ms = 0;
  // Exit once no task was available for this long; 0 = never (a service worker). `lrod run`
  // stops its in-process workers itself. Default 0.
  int64_t exit_when_idle_ms = 0;

  absl::Status Validate() const;
};

struct WorkerStats {
  uint64_t tasks_done = 0;
  uint64_t tasks_failed = 0;
  uint64_t commits_refused = 0;  // stale leases
};

class Worker {
 public:
  Worker(std::shared_ptr<grpc::Channel> channel, const WorkerOptions& options);
  ~Worker();

  // Works until Stop() (or give_up_after_ms / exit_when_idle_ms). OK after a Stop().
  absl::Status Run();
  // Asks Run() to return: no new leases; with `finish_current` the tasks in hand are finished
  // and committed first, otherwise they are given back (FailTask, retryable) at once.
  void Stop(bool finish_current);

  WorkerStats stats() const;

 private:
  struct Identity {
    uint64_t worker_id = 0;
    uint64_t incarnation = 0;
    uint64_t generation = 0;  // bumps on every registration
  };
  absl::StatusOr<Identity> EnsureRegistered(uint64_t stale_generation);
  void SlotLoop(int slot);
  void HeartbeatLoop();
  // Runs one leased task to its commit; errors are reported to the coordinator.
  void RunTask(const Identity& identity, const v1::TaskAssignment& task);
  absl::StatusOr<v1::LocalResultData> Process(const Identity& identity, const v1::TaskAssignment& task,
                                              grpc::ClientContext* read_context);
  bool Sleep(int64_t ms);  // false when stopping

  std::unique_ptr<v1::Coordinator::Stub> stub_;
  const WorkerOptions options_;

  mutable std::mutex mu_;
  std::condition_variable wake_;
  Identity identity_;
  int64_t lease_ms_ = 20000;
  // Leases in hand, by task id; `lost` (set by the heartbeat thread or Stop) makes the task's
  // thread stop reading and drop its result.
  struct Held {
    uint64_t epoch = 0;
    std::atomic<bool> lost{false};
  };
  std::map<uint64_t, std::shared_ptr<Held>> held_;
  bool stopping_ = false;
  bool finish_current_ = true;
  bool lease_added_ = false;  // wakes the heartbeat thread: a new lease, a new lease period
  absl::Status fatal_;
  WorkerStats stats_;
  int64_t idle_since_ms_ = 0;
  int idle_slots_ = 0;
};

}  // namespace lrod::worker
