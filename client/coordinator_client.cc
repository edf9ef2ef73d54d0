#include "client/coordinator_client.h"

#include <chrono>
#include <cmath>
#include <map>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "proto/grpc_util.h"

namespace lrod::client {
namespace {

std::chrono::system_clock::time_point After(double seconds) {
  return std::chrono::system_clock::now() +
         std::chrono::duration_cast<std::chrono::system_clock::duration>(
             std::chrono::duration<double>(seconds));
}

}  // namespace

absl::Status ConnectOptions::Validate() const {
  if (!std::isfinite(connect_timeout_s) || connect_timeout_s <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("connect_timeout_s must be a finite number > 0, got ", connect_timeout_s));
  }
  if (!std::isfinite(call_timeout_s) || call_timeout_s <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("call_timeout_s must be a finite number > 0, got ", call_timeout_s));
  }
  return absl::OkStatus();
}

void CoordinatorConnection::Prepare(grpc::ClientContext& context, bool unary) const {
  context.set_wait_for_ready(true);
  if (unary) context.set_deadline(After(options.call_timeout_s));
}

absl::Status CoordinatorConnection::Check(const grpc::Status& status) const {
  return Annotate(wire::FromGrpc(status));
}

absl::Status CoordinatorConnection::Annotate(const absl::Status& s) const {
  if ((s.code() == absl::StatusCode::kUnavailable ||
       s.code() == absl::StatusCode::kDeadlineExceeded) &&
      !absl::StrContains(s.message(), address)) {
    return absl::Status(s.code(), absl::StrCat("coordinator at ", address, ": ", s.message()));
  }
  return s;
}

bool WaitForCoordinator(const CoordinatorConnection& connection, double timeout_s) {
  return connection.channel->WaitForConnected(After(timeout_s));
}

absl::StatusOr<CoordinatorConnection> ConnectCoordinator(const std::string& address,
                                                         const ConnectOptions& options) {
  if (address.empty()) {
    return absl::InvalidArgumentError("--coordinator needs an address (host:port)");
  }
  if (auto s = options.Validate(); !s.ok()) return s;
  CoordinatorConnection connection;
  connection.address = address;
  connection.options = options;
  connection.channel = wire::MakeChannel(address);
  if (!WaitForCoordinator(connection, options.connect_timeout_s)) {
    return absl::UnavailableError(absl::StrFormat(
        "cannot reach coordinator at %s (no connection within %g s; is lrod-coordinator "
        "running and listening there?)",
        address, options.connect_timeout_s));
  }
  connection.stub = v1::Coordinator::NewStub(connection.channel);
  return connection;
}

std::string JobStateName(v1::JobState state) {
  switch (state) {
    case v1::JOB_STATE_QUEUED: return "QUEUED";
    case v1::JOB_STATE_RUNNING: return "RUNNING";
    case v1::JOB_STATE_SUCCEEDED: return "SUCCEEDED";
    case v1::JOB_STATE_FAILED: return "FAILED";
    case v1::JOB_STATE_CANCELLED: return "CANCELLED";
    default: return "UNSPECIFIED";
  }
}

bool JobFinished(v1::JobState state) {
  return state == v1::JOB_STATE_SUCCEEDED || state == v1::JOB_STATE_FAILED ||
         state == v1::JOB_STATE_CANCELLED;
}

nlohmann::json JobStatusJson(const v1::JobStatus& s) {
  nlohmann::json evaluations = nlohmann::json::object();
  // Sorted, so the output does not depend on the map's order.
  std::map<std::string, uint64_t> sorted(s.evaluations().begin(), s.evaluations().end());
  for (const auto& [name, count] : sorted) evaluations[name] = count;
  return {{"job_id", s.job_id()},
          {"state", JobStateName(s.state())},
          {"streams", std::vector<std::string>(s.streams().begin(), s.streams().end())},
          {"constraints", s.constraints()},
          {"global_constraints", s.global_constraints()},
          {"awaiting_streams", std::vector<std::string>(s.awaiting_streams().begin(), s.awaiting_streams().end())},
          {"tasks_total", s.tasks_total()},
          {"tasks_queued", s.tasks_queued()},
          {"tasks_leased", s.tasks_leased()},
          {"tasks_done", s.tasks_done()},
          {"tasks_failed", s.tasks_failed()},
          {"partial_models", s.partial_models()},
          {"objects", s.objects()},
          {"frames", s.frames()},
          {"candidates", s.candidates()},
          {"evaluations", evaluations},
          {"seconds", {{"local", s.local_seconds()},
                       {"local_csg", s.local_csg_seconds()},
                       {"global", s.global_seconds()}}},
          {"created_ms", s.created_ms()},
          {"finished_ms", s.finished_ms()},
          {"error", s.error()}};
}

std::string JobProgressLine(const v1::JobStatus& s) {
  std::string line = absl::StrFormat(
      "job %d %s: %d/%d tasks done, %d leased, %d failed; %d partial models", s.job_id(),
      JobStateName(s.state()), s.tasks_done(), s.tasks_total(), s.tasks_leased(),
      s.tasks_failed(), s.partial_models());
  if (s.awaiting_streams_size() > 0) {
    absl::StrAppend(&line, "; following the ingest of ", absl::StrJoin(s.awaiting_streams(), ","));
  }
  if (s.state() == v1::JOB_STATE_SUCCEEDED) absl::StrAppend(&line, "; ", s.objects(), " objects");
  return line;
}

}  // namespace lrod::client
