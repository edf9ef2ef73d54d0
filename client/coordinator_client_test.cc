// Connecting to a coordinator: the bounded wait, errors that name the address, and the JSON of
// a job status.

#include "client/coordinator_client.h"

#include <chrono>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "proto/grpc_util.h"

namespace lrod::client {
namespace {

// Answers GetJob for job 5 only.
class FakeJobs final : public v1::Coordinator::Service {
 public:
  grpc::Status GetJob(grpc::ServerContext*, const v1::JobRequest* request,
                      v1::JobStatus* reply) override {
    if (request->job_id() != 5) return grpc::Status(grpc::StatusCode::NOT_FOUND, "no job 6");
    reply->set_job_id(5);
    reply->set_state(v1::JOB_STATE_RUNNING);
    return grpc::Status::OK;
  }
};

TEST(JobStateName, EveryState) {
  EXPECT_EQ(JobStateName(v1::JOB_STATE_QUEUED), "QUEUED");
  EXPECT_EQ(JobStateName(v1::JOB_STATE_RUNNING), "RUNNING");
  EXPECT_EQ(JobStateName(v1::JOB_STATE_SUCCEEDED), "SUCCEEDED");
  EXPECT_EQ(JobStateName(v1::JOB_STATE_FAILED), "FAILED");
  EXPECT_EQ(JobStateName(v1::JOB_STATE_CANCELLED), "CANCELLED");
  EXPECT_EQ(JobStateName(v1::JOB_STATE_UNSPECIFIED), "UNSPECIFIED");
  EXPECT_FALSE(JobFinished(v1::JOB_STATE_QUEUED));
  EXPECT_FALSE(JobFinished(v1::JOB_STATE_RUNNING));
  EXPECT_TRUE(JobFinished(v1::JOB_STATE_SUCCEEDED));
  EXPECT_TRUE(JobFinished(v1::JOB_STATE_FAILED));
  EXPECT_TRUE(JobFinished(v1::JOB_STATE_CANCELLED));
}

TEST(JobStatusJson, NamesTheStateAndCarriesTheCounts) {
  v1::JobStatus s;
  s.set_job_id(12);
  s.set_state(v1::JOB_STATE_FAILED);
  s.add_streams("a");
  s.add_streams("b");
  s.set_tasks_total(7);
  s.set_tasks_done(5);
  s.set_tasks_failed(1);
  s.set_tasks_leased(1);
  s.set_partial_models(30);
  s.set_frames(400);
  s.set_candidates(2000);
  (*s.mutable_evaluations())["seq"] = 9;
  (*s.mutable_evaluations())["app"] = 4;
  s.set_local_seconds(12.5);
  s.set_local_csg_seconds(3.25);
  s.set_error("task 3: out of memory");
  const nlohmann::json j = JobStatusJson(s);
  EXPECT_EQ(j["job_id"], 12);
  EXPECT_EQ(j["state"], "FAILED");
  EXPECT_EQ(j["streams"], nlohmann::json({"a", "b"}));
  EXPECT_EQ(j["tasks_total"], 7);
  EXPECT_EQ(j["tasks_done"], 5);
  EXPECT_EQ(j["tasks_failed"], 1);
  EXPECT_EQ(j["tasks_leased"], 1);
  EXPECT_EQ(j["tasks_queued"], 0);
  EXPECT_EQ(j["partial_models"], 30);
  EXPECT_EQ(j["objects"], 0);
  EXPECT_EQ(j["frames"], 400);
  EXPECT_EQ(j["candidates"], 2000);
  EXPECT_EQ(j["evaluations"], nlohmann::json({{"app", 4}, {"seq", 9}}));
  EXPECT_EQ(j["seconds"]["local"], 12.5);
  EXPECT_EQ(j["seconds"]["local_csg"], 3.25);
  EXPECT_EQ(j["error"], "task 3: out of memory");
  EXPECT_EQ(JobProgressLine(s), "job 12 FAILED: 5/7 tasks done, 1 leased, 1 failed; 30 partial models");
  EXPECT_EQ(j["awaiting_streams"], nlohmann::json::array());
  s.add_awaiting_streams("b");
  EXPECT_EQ(JobStatusJson(s)["awaiting_streams"], nlohmann::json({"b"}));
  EXPECT_EQ(JobProgressLine(s),
            "job 12 FAILED: 5/7 tasks done, 1 leased, 1 failed; 30 partial models; following the ingest of b");
}

TEST(ConnectCoordinator, NobodyListeningIsUnavailableNamingTheAddressAfterTheTimeout) {
  // Bind and drop a port so that nothing listens on it.
  int port = 0;
  {
    FakeJobs service;
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&service);
    builder.BuildAndStart()->Shutdown();
  }
  ASSERT_GT(port, 0);
  const std::string address = "127.0.0.1:" + std::to_string(port);
  ConnectOptions options;
  options.connect_timeout_s = 0.3;
  const auto t0 = std::chrono::steady_clock::now();
  const auto connection = ConnectCoordinator(address, options);
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(connection.ok());
  EXPECT_EQ(connection.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(std::string(connection.status().message()).rfind("cannot reach coordinator at " + address, 0), 0u)
      << connection.status();
  EXPECT_GE(waited, 0.25);
  EXPECT_LT(waited, 3.0);
}

TEST(ConnectCoordinator, BadOptionsAndEmptyAddressAreInvalid) {
  EXPECT_EQ(ConnectCoordinator("").status().code(), absl::StatusCode::kInvalidArgument);
  ConnectOptions options;
  options.connect_timeout_s = 0;
  EXPECT_EQ(std::string(ConnectCoordinator("localhost:1", options).status().message()),
            "connect_timeout_s must be a finite number > 0, got 0");
  options = {};
  options.call_timeout_s = -1;
  EXPECT_EQ(options.Validate().code(), absl::StatusCode::kInvalidArgument);
}

TEST(ConnectCoordinator, CallsAServerAndKeepsItsErrors) {
  FakeJobs service;
  int port = 0;
  grpc::ServerBuilder builder;
  wire::ConfigureServerBuilder(builder);
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  ASSERT_GT(port, 0);
  const std::string address = "127.0.0.1:" + std::to_string(port);
  auto connection = ConnectCoordinator(address);
  ASSERT_TRUE(connection.ok()) << connection.status();

  v1::JobRequest request;
  request.set_job_id(5);
  v1::JobStatus status;
  {
    grpc::ClientContext context;
    connection->Prepare(context, /*unary=*/true);
    ASSERT_TRUE(connection->Check(connection->stub->GetJob(&context, request, &status)).ok());
    EXPECT_EQ(status.state(), v1::JOB_STATE_RUNNING);
  }
  {
    request.set_job_id(6);
    grpc::ClientContext context;
    connection->Prepare(context, /*unary=*/true);
    const absl::Status s = connection->Check(connection->stub->GetJob(&context, request, &status));
    EXPECT_EQ(s.code(), absl::StatusCode::kNotFound);
    EXPECT_EQ(std::string(s.message()), "no job 6");  // not about reaching it: unchanged
  }
  EXPECT_EQ(std::string(connection->Annotate(absl::UnavailableError("socket closed")).message()),
            "coordinator at " + address + ": socket closed");
  server->Shutdown();
}

}  // namespace
}  // namespace lrod::client
