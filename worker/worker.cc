#include "worker/worker.h"

#include <unistd.h>

#include <chrono>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "discovery/candidate_generator.h"
#include "discovery/registry.h"
#include "pipeline/pipeline.h"
#include "proto/convert.h"
#include "proto/grpc_util.h"
#include "proto/ids.h"
#include "results/results.h"

namespace lrod::worker {
namespace {

using Clock = std::chrono::steady_clock;

int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now().time_since_epoch()).count();
}

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void SetDeadline(grpc::ClientContext& context, int64_t ms) {
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(ms));
}

bool Unreachable(const absl::Status& s) {
  return absl::IsUnavailable(s) || absl::IsDeadlineExceeded(s);
}

std::string DefaultName() {
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  return absl::StrCat(host, ":", getpid());
}

}  // namespace

absl::Status WorkerOptions::Validate() const {
  if (threads < 1) return absl::InvalidArgumentError("threads must be >= 1");
  if (heartbeat_ms < 0) return absl::InvalidArgumentError("heartbeat_ms must be >= 0");
  if (max_backoff_ms < 1) return absl::InvalidArgumentError("max_backoff_ms must be >= 1");
  if (give_up_after_ms < 0) return absl::InvalidArgumentError("give_up_after_ms must be >= 0");
  if (exit_when_idle_ms < 0) return absl::InvalidArgumentError("exit_when_idle_ms must be >= 0");
  return absl::OkStatus();
}

Worker::Worker(std::shared_ptr<grpc::Channel> channel, const WorkerOptions& options)
    : stub_(v1::Coordinator::NewStub(std::move(channel))), options_(options) {}

Worker::~Worker() { Stop(false); }

WorkerStats Worker::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

void Worker::Stop(bool finish_current) {
  std::vector<std::pair<uint64_t, uint64_t>> give_back;
  Identity me;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ && (finish_current || !finish_current_)) return;
    stopping_ = true;
    finish_current_ = finish_current;
    if (!finish_current) {
      for (auto& [task_id, held] : held_) {
        if (!held->lost.exchange(true)) give_back.emplace_back(task_id, held->epoch);
      }
    }
    me = identity_;
  }
  wake_.notify_all();
  for (const auto& [task_id, epoch] : give_back) {
    grpc::ClientContext context;
    SetDeadline(context, 2000);
    v1::FailTaskRequest request;
    request.mutable_worker()->set_worker_id(me.worker_id);
    request.mutable_worker()->set_incarnation(me.incarnation);
    request.mutable_lease()->set_task_id(task_id);
    request.mutable_lease()->set_epoch(epoch);
    request.set_error("the worker was stopped before finishing");
    request.set_retryable(true);
    v1::FailTaskReply reply;
    (void)stub_->FailTask(&context, request, &reply);
  }
}

bool Worker::Sleep(int64_t ms) {
  std::unique_lock<std::mutex> lock(mu_);
  wake_.wait_for(lock, std::chrono::milliseconds(ms), [&] { return stopping_; });
  return !stopping_;
}

absl::StatusOr<Worker::Identity> Worker::EnsureRegistered(uint64_t stale_generation) {
  std::lock_guard<std::mutex> lock(mu_);
  if (identity_.generation != 0 && identity_.generation != stale_generation) return identity_;
  v1::RegisterWorkerRequest request;
  request.set_name(options_.name.empty() ? DefaultName() : options_.name);
  request.set_threads(static_cast<uint32_t>(options_.threads));
  v1::RegisterWorkerReply reply;
  grpc::ClientContext context;
  SetDeadline(context, 5000);
  LROD_RETURN_IF_ERROR(wire::FromGrpc(stub_->RegisterWorker(&context, request, &reply)));
  // Leases of the previous registration are void.
  for (auto& [task_id, held] : held_) held->lost = true;
  identity_.worker_id = reply.worker_id();
  identity_.incarnation = reply.incarnation();
  ++identity_.generation;
  lease_ms_ = static_cast<int64_t>(reply.lease_seconds()) * 1000;
  spdlog::info("registered as worker {} (incarnation {}), lease {} s", reply.worker_id(),
               reply.incarnation(), reply.lease_seconds());
  return identity_;
}

absl::Status Worker::Run() {
  LROD_RETURN_IF_ERROR(options_.Validate());
  {
    std::lock_guard<std::mutex> lock(mu_);
    idle_since_ms_ = NowMs();
  }
  std::thread heartbeat([this] { HeartbeatLoop(); });
  std::vector<std::thread> slots;
  for (int i = 0; i < options_.threads; ++i) slots.emplace_back([this, i] { SlotLoop(i); });
  for (auto& t : slots) t.join();
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  wake_.notify_all();
  heartbeat.join();
  std::lock_guard<std::mutex> lock(mu_);
  return fatal_;
}

void Worker::SlotLoop(int slot) {
  uint64_t stale_generation = 0;
  int64_t backoff_ms = 50;
  int64_t unreachable_since_ms = 0;
  bool idle = false;
  auto unreachable = [&](const absl::Status& status) {
    const int64_t now = NowMs();
    if (unreachable_since_ms == 0) {
      unreachable_since_ms = now;
      spdlog::warn("slot {}: coordinator unreachable ({}); retrying", slot, std::string(status.message()));
    }
    if (options_.give_up_after_ms > 0 && now - unreachable_since_ms > options_.give_up_after_ms) {
      std::lock_guard<std::mutex> lock(mu_);
      if (fatal_.ok()) {
        fatal_ = absl::UnavailableError(absl::StrCat("coordinator unreachable for ",
                                                     options_.give_up_after_ms, " ms: ", status.message()));
      }
      stopping_ = true;
      wake_.notify_all();
      return;
    }
    Sleep(backoff_ms);
    backoff_ms = std::min(options_.max_backoff_ms, backoff_ms * 2);
  };
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stopping_) return;
    }
    absl::StatusOr<Identity> me = EnsureRegistered(stale_generation);
    if (!me.ok()) {
      unreachable(me.status());
      continue;
    }
    v1::LeaseTaskRequest request;
    request.mutable_worker()->set_worker_id(me->worker_id);
    request.mutable_worker()->set_incarnation(me->incarnation);
    v1::LeaseTaskReply reply;
    grpc::ClientContext context;
    SetDeadline(context, 10000);
    absl::Status status = wire::FromGrpc(stub_->LeaseTask(&context, request, &reply));
    if (Unreachable(status)) {
      unreachable(status);
      continue;
    }
    if (unreachable_since_ms != 0) spdlog::info("slot {}: coordinator reachable again", slot);
    unreachable_since_ms = 0;
    backoff_ms = 50;
    if (absl::IsUnauthenticated(status)) {
      stale_generation = me->generation;  // the coordinator restarted: register again
      continue;
    }
    if (!status.ok()) {
      // Draining (FAILED_PRECONDITION) or a transient error: ask again a little later.
      Sleep(500);
      continue;
    }
    if (!reply.has_task()) {
      const int64_t now = NowMs();
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (!idle) {
          idle = true;
          if (++idle_slots_ == options_.threads) idle_since_ms_ = now;
        }
        if (options_.exit_when_idle_ms > 0 && idle_slots_ == options_.threads &&
            now - idle_since_ms_ > options_.exit_when_idle_ms) {
          stopping_ = true;
          wake_.notify_all();
          return;
        }
      }
      Sleep(std::max<uint32_t>(reply.retry_after_ms(), 10));
      continue;
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (idle) {
        idle = false;
        --idle_slots_;
      }
    }
    RunTask(*me, reply.task());
  }
}

void Worker::RunTask(const Identity& identity, const v1::TaskAssignment& task) {
  auto held = std::make_shared<Held>();
  held->epoch = task.epoch();
  {
    std::lock_guard<std::mutex> lock(mu_);
    held_[task.task_id()] = held;
    lease_added_ = true;
  }
  wake_.notify_all();
  spdlog::info("task {} (job {}, stream '{}', {} sequence(s) from {}, {} frames): started", task.task_id(),
               task.job_id(), task.stream(), task.sequence_ids_size(),
               task.sequence_ids_size() > 0 ? task.sequence_ids(0) : 0, task.frames());
  grpc::ClientContext read_context;
  absl::StatusOr<v1::LocalResultData> result = Process(identity, task, &read_context);

  v1::WorkerIdentity who;
  who.set_worker_id(identity.worker_id);
  who.set_incarnation(identity.incarnation);
  v1::TaskLease lease;
  lease.set_task_id(task.task_id());
  lease.set_epoch(task.epoch());
  auto forget = [&] {
    std::lock_guard<std::mutex> lock(mu_);
    held_.erase(task.task_id());
  };
  if (held->lost) {
    spdlog::warn("task {}: lease lost; result dropped", task.task_id());
    forget();
    return;
  }
  if (!result.ok()) {
    spdlog::error("task {} failed: {}", task.task_id(), std::string(result.status().message()));
    v1::FailTaskRequest request;
    *request.mutable_worker() = who;
    *request.mutable_lease() = lease;
    request.set_error(std::string(result.status().message()));
    // Bad configuration or data fails the same way on every worker: do not retry it.
    request.set_retryable(!absl::IsInvalidArgument(result.status()));
    v1::FailTaskReply reply;
    grpc::ClientContext context;
    SetDeadline(context, 5000);
    (void)stub_->FailTask(&context, request, &reply);
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.tasks_failed;
    held_.erase(task.task_id());
    return;
  }
  v1::CompleteTaskRequest request;
  *request.mutable_worker() = who;
  *request.mutable_lease() = lease;
  *request.mutable_result() = std::move(*result);
  // A commit is idempotent, so it is retried while the coordinator is unreachable.
  int64_t backoff_ms = 50;
  for (int attempt = 0;; ++attempt) {
    v1::CompleteTaskReply reply;
    grpc::ClientContext context;
    SetDeadline(context, 30000);
    absl::Status status = wire::FromGrpc(stub_->CompleteTask(&context, request, &reply));
    if (status.ok()) {
      spdlog::info("task {}: committed{}", task.task_id(), reply.duplicate() ? " (duplicate)" : "");
      std::lock_guard<std::mutex> lock(mu_);
      ++stats_.tasks_done;
      break;
    }
    if (Unreachable(status) && !held->lost && attempt < 40) {
      std::unique_lock<std::mutex> lock(mu_);
      wake_.wait_for(lock, std::chrono::milliseconds(backoff_ms));
      backoff_ms = std::min(options_.max_backoff_ms, backoff_ms * 2);
      continue;
    }
    spdlog::warn("task {}: commit refused: {}", task.task_id(), std::string(status.message()));
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.commits_refused;
    break;
  }
  forget();
}

absl::StatusOr<v1::LocalResultData> Worker::Process(const Identity& identity, const v1::TaskAssignment& task,
                                                    grpc::ClientContext* read_context) {
  const Clock::time_point start = Clock::now();
  nlohmann::json config;
  try {
    config = nlohmann::json::parse(task.config_json());
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("task configuration: ", e.what()));
  }
  LROD_ASSIGN_OR_RETURN(pipeline::PipelineOptions options, pipeline::OptionsFromJson(config));
  LROD_ASSIGN_OR_RETURN(discovery::BoundExpression theta,
                        discovery::BoundExpression::Parse(options.local.expression,
                                                          discovery::ConstraintRegistry::Builtin(),
                                                          options.local.constraint_options));
  LROD_ASSIGN_OR_RETURN(std::unique_ptr<discovery::CandidateGenerator> generator,
                        discovery::CandidateGeneratorRegistry::Builtin().Create(
                            options.candidate_generator, options.generator_options));
  LROD_ASSIGN_OR_RETURN(CameraIntrinsics intrinsics, wire::FromProto(task.intrinsics()));

  std::shared_ptr<Held> held;
  {
    std::lock_guard<std::mutex> lock(mu_);
    held = held_[task.task_id()];
  }
  v1::ReadSequenceRequest request;
  request.mutable_worker()->set_worker_id(identity.worker_id);
  request.mutable_worker()->set_incarnation(identity.incarnation);
  request.mutable_lease()->set_task_id(task.task_id());
  request.mutable_lease()->set_epoch(task.epoch());
  std::unique_ptr<grpc::ClientReader<v1::FrameData>> reader = stub_->ReadSequence(read_context, request);
  std::vector<discovery::Candidate> candidates;
  v1::FrameData data;
  uint64_t frames = 0;
  double candidate_seconds = 0.0;
  while (reader->Read(&data)) {
    if (held->lost) {
      read_context->TryCancel();
      break;
    }
    const Clock::time_point t0 = Clock::now();
    LROD_ASSIGN_OR_RETURN(Frame frame, wire::DecodeFrame(data, intrinsics));
    if (!frame.pose.has_value()) {
      return absl::DataLossError(absl::StrCat("task ", task.task_id(), ": stored frame ", data.index(),
                                              " has no pose"));
    }
    discovery::FrameContext context;
    context.frame_id = wire::JobFrameId(task.stream_ordinal(), data.index());
    context.sequence_id = wire::JobSequenceId(task.stream_ordinal(), data.sequence_id());
    context.frame_kept = true;
    frame.index = context.frame_id;
    LROD_ASSIGN_OR_RETURN(std::vector<discovery::Candidate> of_frame,
                          pipeline::FrameCandidates(*generator, frame, intrinsics, context, options.features));
    for (auto& c : of_frame) candidates.push_back(std::move(c));
    candidate_seconds += SecondsSince(t0);
    ++frames;
  }
  absl::Status read_status = wire::FromGrpc(reader->Finish());
  if (held->lost) return absl::AbortedError("lease lost");
  LROD_RETURN_IF_ERROR(read_status);
  if (frames != task.frames()) {
    return absl::DataLossError(absl::StrCat("task ", task.task_id(), ": read ", frames,
                                            " frames, the sequence has ", task.frames()));
  }
  const Clock::time_point local_start = Clock::now();
  LROD_ASSIGN_OR_RETURN(pipeline::SequenceOutput out, pipeline::RunSequence(std::move(candidates), theta, options));

  v1::LocalResultData result;
  for (const auto& pm : out.local.partial_models) wire::ToProto(pm, result.add_partial_models());
  for (const auto& m : out.members) {
    v1::MemberCandidateData& d = *result.add_members();
    d.set_id(m.id);
    d.set_frame_index(m.frame_index);
    d.set_timestamp(m.timestamp);
    d.set_sequence_id(m.sequence_id);
    d.set_width(m.width);
    d.set_height(m.height);
    for (uint32_t v : results::EncodeMaskRuns(m.pixels)) d.add_mask_runs(v);
    d.set_partial_model_id(m.partial_model_id);
  }
  wire::ToProto(out.local.counters, result.mutable_counters());
  result.set_candidates(out.candidates);
  result.set_candidate_seconds(candidate_seconds);
  result.set_local_seconds(SecondsSince(local_start));
  result.set_csg_seconds(out.local.csg_seconds);
  spdlog::info("task {}: {} frames, {} candidates, {} partial models in {:.2f} s", task.task_id(), frames,
               out.candidates, out.local.partial_models.size(), SecondsSince(start));
  return result;
}

void Worker::HeartbeatLoop() {
  for (;;) {
    int64_t period = 0;
    Identity me;
    v1::HeartbeatRequest request;
    std::vector<std::pair<uint64_t, std::shared_ptr<Held>>> leases;
    {
      std::unique_lock<std::mutex> lock(mu_);
      period = options_.heartbeat_ms > 0 ? options_.heartbeat_ms : std::max<int64_t>(100, lease_ms_ / 3);
      // Woken early by a new lease: the first heartbeat then uses the period of the lease the
      // coordinator granted, not the default one this thread started with.
      wake_.wait_for(lock, std::chrono::milliseconds(period),
                     [&] { return (stopping_ && held_.empty()) || lease_added_; });
      if (stopping_ && held_.empty()) return;
      if (lease_added_) {
        lease_added_ = false;
        continue;
      }
      if (held_.empty() || identity_.generation == 0) continue;
      me = identity_;
      for (auto& [task_id, held] : held_) {
        if (held->lost) continue;
        v1::TaskLease& lease = *request.add_leases();
        lease.set_task_id(task_id);
        lease.set_epoch(held->epoch);
        leases.emplace_back(task_id, held);
      }
    }
    if (leases.empty()) continue;
    request.mutable_worker()->set_worker_id(me.worker_id);
    request.mutable_worker()->set_incarnation(me.incarnation);
    v1::HeartbeatReply reply;
    grpc::ClientContext context;
    SetDeadline(context, std::max<int64_t>(1000, period));
    absl::Status status = wire::FromGrpc(stub_->Heartbeat(&context, request, &reply));
    if (absl::IsUnauthenticated(status)) {
      // The coordinator restarted and forgot us: every lease we hold is void.
      for (auto& [task_id, held] : leases) held->lost = true;
      continue;
    }
    if (!status.ok()) continue;  // unreachable: keep trying; the coordinator decides expiry
    for (const v1::TaskLease& lost : reply.lost()) {
      for (auto& [task_id, held] : leases) {
        if (task_id == lost.task_id() && held->epoch == lost.epoch()) held->lost = true;
      }
    }
  }
}

}  // namespace lrod::worker
