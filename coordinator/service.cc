#include "coordinator/service.h"

#include <grpcpp/health_check_service_interface.h>

#include "absl/strings/str_cat.h"
#include "proto/grpc_util.h"

namespace lrod::coordinator {
namespace {

using wire::ToGrpc;

// Status of a StatusOr, or OK after moving its value into *out.
template <class T>
grpc::Status Reply(absl::StatusOr<T> result, T* out) {
  if (!result.ok()) return ToGrpc(result.status());
  *out = std::move(*result);
  return grpc::Status::OK;
}

constexpr size_t kExportChunkBytes = 1 << 20;

}  // namespace

grpc::Status CoordinatorService::Ingest(grpc::ServerContext* context,
                                        grpc::ServerReader<v1::IngestRequest>* reader,
                                        v1::IngestReply* reply) {
  v1::IngestRequest request;
  if (!reader->Read(&request)) return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "empty ingest stream");
  if (!request.has_header()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "the first ingest message must be the header");
  }
  absl::StatusOr<std::unique_ptr<Coordinator::IngestSession>> session =
      coordinator_->StartIngest(request.header());
  if (!session.ok()) return ToGrpc(session.status());
  while (reader->Read(&request)) {
    if (request.item_case() == v1::IngestRequest::kAbandon) {
      return ToGrpc((*session)->Abandon());
    }
    if (!request.has_frame()) {
      (void)(*session)->Abandon();
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "a second header in one ingest stream");
    }
    absl::Status added = (*session)->Add(request.frame());
    if (!added.ok()) {
      (void)(*session)->Abandon();
      return ToGrpc(added);
    }
  }
  // Read() is false both when the client finished and when the call broke off.
  if (context->IsCancelled()) {
    (void)(*session)->Abandon();
    return grpc::Status(grpc::StatusCode::CANCELLED, "the client went away; accepted frames are stored");
  }
  return Reply((*session)->Finish(), reply);
}

grpc::Status CoordinatorService::SubmitJob(grpc::ServerContext*, const v1::SubmitJobRequest* request,
                                           v1::SubmitJobReply* reply) {
  absl::StatusOr<uint64_t> id = coordinator_->SubmitJob(*request);
  if (!id.ok()) return ToGrpc(id.status());
  reply->set_job_id(*id);
  return grpc::Status::OK;
}

grpc::Status CoordinatorService::GetJob(grpc::ServerContext*, const v1::JobRequest* request,
                                        v1::JobStatus* reply) {
  return Reply(coordinator_->GetJob(request->job_id()), reply);
}

grpc::Status CoordinatorService::WatchJob(grpc::ServerContext* context, const v1::JobRequest* request,
                                          grpc::ServerWriter<v1::JobStatus>* writer) {
  // The status now, then after every change; at least once a second so a client notices a
  // vanished server.
  uint64_t version = 0;
  for (;;) {
    absl::StatusOr<v1::JobStatus> status = coordinator_->WaitForJob(request->job_id(), &version, 1000);
    if (!status.ok()) return ToGrpc(status.status());
    if (context->IsCancelled() || !writer->Write(*status)) return grpc::Status::CANCELLED;
    const v1::JobState s = status->state();
    if (s == v1::JOB_STATE_SUCCEEDED || s == v1::JOB_STATE_FAILED || s == v1::JOB_STATE_CANCELLED) {
      return grpc::Status::OK;
    }
  }
}

grpc::Status CoordinatorService::CancelJob(grpc::ServerContext*, const v1::JobRequest* request,
                                           v1::JobStatus* reply) {
  return Reply(coordinator_->CancelJob(request->job_id()), reply);
}

grpc::Status CoordinatorService::ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*,
                                          v1::ListJobsReply* reply) {
  for (auto& job : coordinator_->ListJobs()) *reply->add_jobs() = std::move(job);
  return grpc::Status::OK;
}

grpc::Status CoordinatorService::ListObjects(grpc::ServerContext*, const v1::ListObjectsRequest* request,
                                             v1::ListObjectsReply* reply) {
  absl::StatusOr<std::vector<v1::ObjectSummary>> objects = coordinator_->ListObjects(request->filter());
  if (!objects.ok()) return ToGrpc(objects.status());
  for (auto& o : *objects) *reply->add_objects() = std::move(o);
  return grpc::Status::OK;
}

grpc::Status CoordinatorService::GetObject(grpc::ServerContext*, const v1::ObjectRequest* request,
                                           v1::ObjectDetail* reply) {
  return Reply(coordinator_->GetObject(request->object_id()), reply);
}

grpc::Status CoordinatorService::ExportObject(grpc::ServerContext*, const v1::ObjectRequest* request,
                                              grpc::ServerWriter<v1::ExportChunk>* writer) {
  absl::StatusOr<std::string> ply = coordinator_->ExportObjectPly(request->object_id());
  if (!ply.ok()) return ToGrpc(ply.status());
  for (size_t at = 0; at < ply->size(); at += kExportChunkBytes) {
    v1::ExportChunk chunk;
    chunk.set_data(ply->substr(at, kExportChunkBytes));
    if (!writer->Write(chunk)) return grpc::Status::CANCELLED;
  }
  return grpc::Status::OK;
}

grpc::Status CoordinatorService::RegisterWorker(grpc::ServerContext*, const v1::RegisterWorkerRequest* request,
                                                v1::RegisterWorkerReply* reply) {
  return Reply(coordinator_->RegisterWorker(*request), reply);
}

grpc::Status CoordinatorService::LeaseTask(grpc::ServerContext*, const v1::LeaseTaskRequest* request,
                                           v1::LeaseTaskReply* reply) {
  return Reply(coordinator_->LeaseTask(request->worker()), reply);
}

grpc::Status CoordinatorService::Heartbeat(grpc::ServerContext*, const v1::HeartbeatRequest* request,
                                           v1::HeartbeatReply* reply) {
  return Reply(coordinator_->Heartbeat(*request), reply);
}

grpc::Status CoordinatorService::ReadSequence(grpc::ServerContext* context,
                                              const v1::ReadSequenceRequest* request,
                                              grpc::ServerWriter<v1::FrameData>* writer) {
  return ToGrpc(coordinator_->ReadSequence(request->worker(), request->lease(), [&](const v1::FrameData& f) {
    return !context->IsCancelled() && writer->Write(f);
  }));
}

grpc::Status CoordinatorService::CompleteTask(grpc::ServerContext*, const v1::CompleteTaskRequest* request,
                                              v1::CompleteTaskReply* reply) {
  return Reply(coordinator_->CompleteTask(*request), reply);
}

grpc::Status CoordinatorService::FailTask(grpc::ServerContext*, const v1::FailTaskRequest* request,
                                          v1::FailTaskReply*) {
  return ToGrpc(coordinator_->FailTask(*request));
}

std::shared_ptr<grpc::Channel> RunningServer::InProcessChannel() {
  grpc::ChannelArguments args = wire::DefaultChannelArguments();
  return server->InProcessChannel(args);
}

void RunningServer::Shutdown(int64_t grace_ms) {
  if (!server) return;
  if (auto* health = server->GetHealthCheckService()) health->SetServingStatus(false);
  server->Shutdown(std::chrono::system_clock::now() + std::chrono::milliseconds(grace_ms));
  server->Wait();
}

absl::StatusOr<RunningServer> StartServer(Coordinator* coordinator, const std::string& address) {
  grpc::EnableDefaultHealthCheckService(true);
  RunningServer running;
  running.service = std::make_unique<CoordinatorService>(coordinator);
  grpc::ServerBuilder builder;
  wire::ConfigureServerBuilder(builder);
  if (!address.empty()) {
    builder.AddListeningPort(address, grpc::InsecureServerCredentials(), &running.port);
  }
  builder.RegisterService(running.service.get());
  running.server = builder.BuildAndStart();
  if (!running.server || (!address.empty() && running.port == 0)) {
    return absl::UnavailableError(absl::StrCat("cannot listen on ", address,
                                               " (address in use or not valid)"));
  }
  if (auto* health = running.server->GetHealthCheckService()) health->SetServingStatus(true);
  return running;
}

}  // namespace lrod::coordinator
