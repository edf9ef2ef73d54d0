#pragma once
// How the `lrod` client commands reach the coordinator (DESIGN.md §3, §9): one channel with the
// wire limits, a bounded wait for the coordinator to answer, deadlines on unary calls, error
// messages that name the address, and the JSON that `--json` prints for a job.

#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>
#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "proto/lrod.grpc.pb.h"

namespace lrod::client {

struct ConnectOptions {
  // How long to wait for the coordinator to accept a connection before giving up with
  // UNAVAILABLE "cannot reach coordinator at ADDR". Default 5 s. Must be finite and > 0.
  double connect_timeout_s = 5.0;
  // Deadline of each unary call (GetJob, SubmitJob, ListObjects, ...); streaming calls (Ingest,
  // WatchJob, ExportObject) have none, as they last as long as their data. Default 60 s.
  // Must be finite and > 0.
  double call_timeout_s = 60.0;

  absl::Status Validate() const;
};

struct CoordinatorConnection {
  std::string address;
  ConnectOptions options;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::Coordinator::StubInterface> stub;

  // Prepares a context: wait_for_ready (a call made while the channel reconnects waits for it
  // instead of failing at once) and, for unary calls, the call deadline.
  void Prepare(grpc::ClientContext& context, bool unary) const;
  // The call's status as an absl::Status; UNAVAILABLE and DEADLINE_EXCEEDED name the address
  // ("coordinator at ADDR: ...") since they are about reaching it, not about the request.
  absl::Status Check(const grpc::Status& status) const;
  // The same for a status that came back through other code (IngestDataset).
  absl::Status Annotate(const absl::Status& status) const;
};

// A channel to `address` (host:port) made by wire::MakeChannel, connected: waits up to
// options.connect_timeout_s for the coordinator to accept the connection. INVALID_ARGUMENT for
// an empty address or bad options; UNAVAILABLE "cannot reach coordinator at ADDR (...)" when it
// does not answer in time.
absl::StatusOr<CoordinatorConnection> ConnectCoordinator(const std::string& address,
                                                         const ConnectOptions& options = {});

// Waits up to `timeout_s` for the channel to be connected again (after a coordinator restart).
bool WaitForCoordinator(const CoordinatorConnection& connection, double timeout_s);

// "QUEUED", "RUNNING", "SUCCEEDED", "FAILED", "CANCELLED" ("UNSPECIFIED" for 0 or unknown).
std::string JobStateName(v1::JobState state);
// SUCCEEDED, FAILED or CANCELLED: the job will not change any more.
bool JobFinished(v1::JobState state);

// What `lrod status --json` prints: job_id, state (JobStateName), streams, constraints,
// global_constraints, tasks_total / tasks_queued / tasks_leased / tasks_done / tasks_failed,
// partial_models, objects, frames, candidates, evaluations {name: count}, seconds {local,
// global}, created_ms, finished_ms, and error (empty unless FAILED or CANCELLED).
nlohmann::json JobStatusJson(const v1::JobStatus& status);

// One line of progress: "RUNNING: 3/10 tasks done, 2 leased, 0 failed; 14 partial models".
std::string JobProgressLine(const v1::JobStatus& status);

}  // namespace lrod::client
