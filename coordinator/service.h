#pragma once
// gRPC in front of Coordinator (proto/lrod.proto): each RPC converts, calls, converts back.
// No logic lives here that `lrod run`'s in-process use would miss.

#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "coordinator/coordinator.h"
#include "proto/lrod.grpc.pb.h"

namespace lrod::coordinator {

class CoordinatorService final : public v1::Coordinator::Service {
 public:
  explicit CoordinatorService(Coordinator* coordinator) : coordinator_(coordinator) {}

  grpc::Status Ingest(grpc::ServerContext* context, grpc::ServerReader<v1::IngestRequest>* reader,
                      v1::IngestReply* reply) override;
  grpc::Status SubmitJob(grpc::ServerContext* context, const v1::SubmitJobRequest* request,
                         v1::SubmitJobReply* reply) override;
  grpc::Status GetJob(grpc::ServerContext* context, const v1::JobRequest* request,
                      v1::JobStatus* reply) override;
  grpc::Status WatchJob(grpc::ServerContext* context, const v1::JobRequest* request,
                        grpc::ServerWriter<v1::JobStatus>* writer) override;
  grpc::Status CancelJob(grpc::ServerContext* context, const v1::JobRequest* request,
                         v1::JobStatus* reply) override;
  grpc::Status ListJobs(grpc::ServerContext* context, const v1::ListJobsRequest* request,
                        v1::ListJobsReply* reply) override;
  grpc::Status ListObjects(grpc::ServerContext* context, const v1::ListObjectsRequest* request,
                           v1::ListObjectsReply* reply) override;
  grpc::Status GetObject(grpc::ServerContext* context, const v1::ObjectRequest* request,
                         v1::ObjectDetail* reply) override;
  grpc::Status ExportObject(grpc::ServerContext* context, const v1::ObjectRequest* request,
                            grpc::ServerWriter<v1::ExportChunk>* writer) override;
  grpc::Status RegisterWorker(grpc::ServerContext* context, const v1::RegisterWorkerRequest* request,
                              v1::RegisterWorkerReply* reply) override;
  grpc::Status LeaseTask(grpc::ServerContext* context, const v1::LeaseTaskRequest* request,
                         v1::LeaseTaskReply* reply) override;
  grpc::Status Heartbeat(grpc::ServerContext* context, const v1::HeartbeatRequest* request,
                         v1::HeartbeatReply* reply) override;
  grpc::Status ReadSequence(grpc::ServerContext* context, const v1::ReadSequenceRequest* request,
                            grpc::ServerWriter<v1::FrameData>* writer) override;
  grpc::Status CompleteTask(grpc::ServerContext* context, const v1::CompleteTaskRequest* request,
                            v1::CompleteTaskReply* reply) override;
  grpc::Status FailTask(grpc::ServerContext* context, const v1::FailTaskRequest* request,
                        v1::FailTaskReply* reply) override;

 private:
  Coordinator* const coordinator_;
};

// A running server: the service, the health service (SERVING while up), the message limits.
// `address` "host:port" (port 0 picks a free one); empty = no port, in-process channel only.
struct RunningServer {
  std::unique_ptr<CoordinatorService> service;
  std::unique_ptr<grpc::Server> server;
  int port = 0;  // the bound port, 0 without an address
  std::shared_ptr<grpc::Channel> InProcessChannel();
  // Stops accepting calls, lets in-flight calls finish for up to `grace_ms`, then cancels them.
  void Shutdown(int64_t grace_ms);
};
absl::StatusOr<RunningServer> StartServer(Coordinator* coordinator, const std::string& address);

}  // namespace lrod::coordinator
