#include "coordinator/coordinator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <regex>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/fault_point.h"
#include "common/status_macros.h"
#include "common/thread_pool.h"
#include "coordinator/records.h"
#include "coordinator/store_layout.h"
#include "discovery/global_step.h"
#include "discovery/motion_filter.h"
#include "discovery/registry.h"
#include "discovery/visual_odometry.h"
#include "pipeline/pipeline.h"
#include "proto/convert.h"
#include "proto/object_filter.h"
#include "results/ply.h"

namespace lrod::coordinator {
namespace {

using storage::Table;
using storage::WriteBatch;

bool Finished(v1::JobState state) {
  return state == v1::JOB_STATE_SUCCEEDED || state == v1::JOB_STATE_FAILED ||
         state == v1::JOB_STATE_CANCELLED;
}

absl::Status ValidStreamName(const std::string& name) {
  static const std::regex kName("[A-Za-z0-9_.-]{1,64}");
  if (!std::regex_match(name, kName)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "stream name '", name, "' must be 1-64 characters of letters, digits, '_', '.', '-'"));
  }
  return absl::OkStatus();
}

std::string FrameName(const v1::FrameData& frame) {
  if (!frame.source().empty()) return absl::StrCat("frame ", frame.index(), " (", frame.source(), ")");
  return absl::StrCat("frame ", frame.index());
}

// Width and height from a PNG's IHDR chunk, without decoding the image.
std::optional<std::pair<int, int>> PngSize(const std::string& bytes) {
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() < 24 || std::memcmp(bytes.data(), kSignature, 8) != 0 ||
      bytes.compare(12, 4, "IHDR") != 0) {
    return std::nullopt;
  }
  auto be32 = [&](size_t at) {
    return (static_cast<uint32_t>(static_cast<unsigned char>(bytes[at])) << 24) |
           (static_cast<uint32_t>(static_cast<unsigned char>(bytes[at + 1])) << 16) |
           (static_cast<uint32_t>(static_cast<unsigned char>(bytes[at + 2])) << 8) |
           static_cast<uint32_t>(static_cast<unsigned char>(bytes[at + 3]));
  };
  return std::make_pair(static_cast<int>(be32(16)), static_cast<int>(be32(20)));
}

// Checks the images of a kept frame cheaply: raw pixels by their byte counts (all DecodeFrame
// checks of them), PNGs by their headers; anything else is decoded fully.
absl::Status CheckImages(const v1::FrameData& frame, const CameraIntrinsics& intrinsics) {
  if (frame.color().empty() || frame.depth().empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        FrameName(frame), " is kept by the motion filter but was sent without images"));
  }
  if (!(frame.depth_scale() > 0.0) || !std::isfinite(frame.depth_scale())) {
    return absl::InvalidArgumentError(absl::StrCat(FrameName(frame), ": depth_scale must be > 0"));
  }
  if (frame.encoding() == v1::IMAGE_ENCODING_RAW) return wire::CheckRawImageSizes(frame, intrinsics);
  const auto color = PngSize(frame.color());
  const auto depth = PngSize(frame.depth());
  if (color.has_value() && depth.has_value()) {
    for (const auto& [what, size] : {std::pair{"colour", *color}, std::pair{"depth", *depth}}) {
      if (size.first != intrinsics.width || size.second != intrinsics.height) {
        return absl::InvalidArgumentError(absl::StrCat(
            FrameName(frame), ": ", what, " image is ", size.first, "x", size.second,
            " but the stream's camera is ", intrinsics.width, "x", intrinsics.height));
      }
    }
    return absl::OkStatus();
  }
  return wire::DecodeFrame(frame, intrinsics).status();
}

}  // namespace

absl::Status CoordinatorOptions::Validate() const {
  if (lease_ms <= 0) return absl::InvalidArgumentError("lease_ms must be > 0");
  if (default_max_attempts < 1) return absl::InvalidArgumentError("default_max_attempts must be >= 1");
  if (ingest_batch_frames < 1) return absl::InvalidArgumentError("ingest_batch_frames must be >= 1");
  if (idle_retry_ms < 1) return absl::InvalidArgumentError("idle_retry_ms must be >= 1");
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// Ingest

class Coordinator::Ingest final : public Coordinator::IngestSession {
 public:
  Ingest(Coordinator* owner, v1::StreamRecord record, discovery::MotionSequencer sequencer,
         CameraIntrinsics intrinsics, std::optional<v1::SequenceRecord> open_sequence)
      : owner_(owner),
        record_(std::move(record)),
        sequencer_(std::move(sequencer)),
        intrinsics_(intrinsics),
        open_(std::move(open_sequence)) {}

  ~Ingest() override {
    std::lock_guard<std::mutex> lock(owner_->mu_);
    owner_->ingesting_.erase(record_.name());
  }

  absl::Status Add(const v1::FrameData& frame) override {
    if (!broken_.ok()) return broken_;
    ++received_;
    if (frame.index() < record_.next_index()) {
      ++duplicate_;
      return absl::OkStatus();
    }
    if (!std::isfinite(frame.timestamp())) {
      return absl::InvalidArgumentError(absl::StrCat(FrameName(frame), ": timestamp is not finite"));
    }
    Eigen::Isometry3d pose;
    const bool has_pose = frame.has_pose();
    if (record_.frames_stored() > 0 && has_pose != record_.has_poses()) {
      return absl::FailedPreconditionError(absl::StrCat(
          FrameName(frame), has_pose ? " has a pose but earlier frames of stream '"
                                     : " has no pose but earlier frames of stream '",
          record_.name(), "' did not: a stream either has poses or not"));
    }
    discovery::MotionSequencer trial = sequencer_;
    if (has_pose) {
      absl::StatusOr<Eigen::Isometry3d> p = wire::FromProto(frame.pose());
      if (!p.ok()) {
        return absl::InvalidArgumentError(absl::StrCat(FrameName(frame), ": pose: ", p.status().message()));
      }
      pose = *p;
    } else {
      // No poses: chain visual odometry here, on every frame, as the pipeline does.
      absl::StatusOr<Frame> decoded = wire::DecodeFrame(frame, intrinsics_);
      if (!decoded.ok()) return decoded.status();
      if (!odometry_.has_value()) {
        LROD_ASSIGN_OR_RETURN(discovery::VisualOdometry vo,
                              discovery::VisualOdometry::Create(intrinsics_, {}));
        odometry_.emplace(std::move(vo));
        trial.StartNewSequence();  // odometry restarts from identity: a new world frame
      }
      LROD_ASSIGN_OR_RETURN(discovery::VisualOdometry::Result tracked, odometry_->Track(*decoded));
      if (!tracked.tracked) trial.StartNewSequence();
      pose = tracked.pose;
    }
    absl::StatusOr<discovery::MotionSequencer::Decision> decision = trial.Push(frame.timestamp(), pose);
    if (!decision.ok()) {
      return absl::InvalidArgumentError(absl::StrCat(FrameName(frame), ": ", decision.status().message()));
    }
    if (decision->kept) LROD_RETURN_IF_ERROR(CheckImages(frame, intrinsics_));

    // Accepted: apply.
    sequencer_ = trial;
    record_.set_has_poses(has_pose);
    if (decision->new_sequence != discovery::SequenceBreak::kNone) CloseOpenSequence();
    if (decision->kept) {
      ++kept_;
      if (!open_.has_value()) {
        open_.emplace();
        open_->set_stream(record_.name());
        open_->set_sequence_id(decision->sequence_id);
        open_->set_first_timestamp(frame.timestamp());
      }
      open_->set_frames(open_->frames() + 1);
      open_->set_last_timestamp(frame.timestamp());
      open_->add_frame_indices(frame.index());
      open_->add_frame_timestamps(frame.timestamp());
      v1::FrameData stored = frame;
      if (!has_pose) wire::ToProto(pose, stored.mutable_pose());
      stored.set_sequence_id(decision->sequence_id);
      batch_.Put(Table::kFrames, keys::Frame(record_.name(), decision->sequence_id, frame.index()),
                 stored.SerializeAsString());
      ++pending_frames_;
    }
    record_.set_next_index(frame.index() + 1);
    record_.set_frames_stored(record_.frames_stored() + 1);
    // A closed sequence is stored at once: a job following the stream can start on it.
    if (pending_frames_ >= owner_->options_.ingest_batch_frames || closed_since_commit_) return Commit();
    return absl::OkStatus();
  }

  absl::StatusOr<v1::IngestReply> Finish() override {
    if (!broken_.ok()) return broken_;
    CloseOpenSequence();
    // The next ingest into this stream starts a sequence of its own.
    sequencer_.StartNewSequence();
    // Stored with the close: after a crash before the following jobs heard of it, Recover
    // still tells that this ingest finished.
    record_.set_ingests_finished(record_.ingests_finished() + 1);
    LROD_RETURN_IF_ERROR(Commit(/*finished=*/true));
    spdlog::info("stream {}: ingest finished, {} frames received ({} already stored), {} kept, {} sequences closed",
                 record_.name(), received_, duplicate_, kept_, closed_);
    v1::IngestReply reply;
    reply.set_stream(record_.name());
    reply.set_frames_received(received_);
    reply.set_frames_durable(record_.frames_stored());
    reply.set_frames_duplicate(duplicate_);
    reply.set_frames_kept(kept_);
    reply.set_sequences_closed(closed_);
    reply.set_sequences_total(record_.sequences_closed());
    return reply;
  }

  absl::Status Abandon() override { return broken_.ok() ? Commit() : broken_; }

 private:
  void CloseOpenSequence() {
    if (!open_.has_value()) return;
    open_->set_closed(true);
    batch_.Put(Table::kSequences, keys::Sequence(record_.name(), open_->sequence_id()),
               open_->SerializeAsString());
    record_.set_sequences_closed(record_.sequences_closed() + 1);
    ++closed_;
    closed_since_commit_ = true;
    open_.reset();
  }

  // One durable write: the frames since the last commit, the open sequence and the stream's
  // sequencer state, together. Then jobs following the stream take the sequences it closed
  // (and, `finished`, stop awaiting it).
  absl::Status Commit(bool finished = false) {
    if (open_.has_value()) {
      batch_.Put(Table::kSequences, keys::Sequence(record_.name(), open_->sequence_id()),
                 open_->SerializeAsString());
    }
    record_.set_has_open_sequence(open_.has_value());
    record_.set_open_sequence_id(open_.has_value() ? open_->sequence_id() : 0);
    ToProto(sequencer_.state(), record_.mutable_sequencer());
    batch_.Put(Table::kStreams, keys::Stream(record_.name()), record_.SerializeAsString());
    LROD_FAULT_POINT("ingest.before_write");
    absl::Status status = owner_->store_->Write(batch_);
    batch_ = WriteBatch();
    pending_frames_ = 0;
    if (!status.ok()) {
      // The frames of the lost batch are counted in record_ already: writing it later would
      // mark them stored, and a re-sent stream would skip them as duplicates. The session ends
      // here; a new ingest resumes from what the store holds.
      broken_ = absl::Status(status.code(), absl::StrCat("storing the ingest of stream '", record_.name(),
                                                         "' failed: ", status.message()));
      return broken_;
    }
    LROD_FAULT_POINT("ingest.stored");
    if (!closed_since_commit_ && !finished) return status;
    closed_since_commit_ = false;
    owner_->IngestCommitted(record_.name(), finished ? std::optional<uint64_t>(record_.ingests_finished())
                                                      : std::nullopt);
    return status;
  }

  Coordinator* const owner_;
  v1::StreamRecord record_;
  discovery::MotionSequencer sequencer_;
  const CameraIntrinsics intrinsics_;
  std::optional<v1::SequenceRecord> open_;
  std::optional<discovery::VisualOdometry> odometry_;
  WriteBatch batch_;
  int pending_frames_ = 0;
  bool closed_since_commit_ = false;
  absl::Status broken_;  // a durable write failed: nothing more is written
  uint64_t received_ = 0, duplicate_ = 0, kept_ = 0, closed_ = 0;
};

absl::StatusOr<std::unique_ptr<Coordinator::IngestSession>> Coordinator::StartIngest(
    const v1::IngestHeader& header) {
  LROD_RETURN_IF_ERROR(ValidStreamName(header.stream()));
  LROD_ASSIGN_OR_RETURN(CameraIntrinsics intrinsics, wire::FromProto(header.intrinsics()));
  discovery::MotionFilterOptions motion;
  try {
    if (!header.motion_options_json().empty()) {
      motion = nlohmann::json::parse(header.motion_options_json()).get<discovery::MotionFilterOptions>();
    }
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("motion options: ", e.what()));
  }
  LROD_RETURN_IF_ERROR(motion.Validate());
  const std::string motion_json = nlohmann::json(motion).dump();

  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!ingesting_.insert(header.stream()).second) {
      return absl::FailedPreconditionError(
          absl::StrCat("stream '", header.stream(), "' is being ingested by another call"));
    }
  }
  // From here the stream is ours; release it on every error path.
  auto release = [&] {
    std::lock_guard<std::mutex> lock(mu_);
    ingesting_.erase(header.stream());
  };
  absl::StatusOr<std::optional<v1::StreamRecord>> existing =
      ReadRecord<v1::StreamRecord>(*store_, Table::kStreams, keys::Stream(header.stream()));
  if (!existing.ok()) {
    release();
    return existing.status();
  }
  v1::StreamRecord record;
  std::optional<v1::SequenceRecord> open;
  absl::StatusOr<discovery::MotionSequencer> sequencer = discovery::MotionSequencer::Create(motion);
  if (existing->has_value()) {
    record = **existing;
    if (record.motion_options_json() != motion_json) {
      release();
      return absl::FailedPreconditionError(absl::StrCat(
          "stream '", header.stream(), "' was ingested with motion options ",
          record.motion_options_json(), "; this ingest asks for ", motion_json,
          ": use the same options or another stream name"));
    }
    absl::StatusOr<CameraIntrinsics> stored = wire::FromProto(record.intrinsics());
    if (!stored.ok() || stored->width != intrinsics.width || stored->height != intrinsics.height ||
        stored->fx != intrinsics.fx || stored->fy != intrinsics.fy || stored->cx != intrinsics.cx ||
        stored->cy != intrinsics.cy) {
      release();
      return absl::FailedPreconditionError(absl::StrCat(
          "stream '", header.stream(), "' was ingested with other camera intrinsics"));
    }
    sequencer = discovery::MotionSequencer::Restore(motion, FromProto(record.sequencer()));
    if (record.has_open_sequence()) {
      absl::StatusOr<std::optional<v1::SequenceRecord>> seq = ReadRecord<v1::SequenceRecord>(
          *store_, Table::kSequences, keys::Sequence(record.name(), record.open_sequence_id()));
      if (!seq.ok() || !seq->has_value()) {
        release();
        return absl::DataLossError(absl::StrCat("stream '", header.stream(), "': open sequence ",
                                                record.open_sequence_id(), " is missing"));
      }
      open = **seq;
    }
  } else {
    record.set_name(header.stream());
    *record.mutable_intrinsics() = header.intrinsics();
    record.set_dataset(header.dataset());
    record.set_motion_options_json(motion_json);
  }
  if (!sequencer.ok()) {
    release();
    return sequencer.status();
  }
  return std::unique_ptr<IngestSession>(
      new Ingest(this, std::move(record), std::move(*sequencer), intrinsics, std::move(open)));
}

// ---------------------------------------------------------------------------------------------
// Construction and recovery

Coordinator::Coordinator(storage::Store* store, const Clock* clock, const CoordinatorOptions& options)
    : store_(store), clock_(clock), options_(options) {}

absl::StatusOr<std::unique_ptr<Coordinator>> Coordinator::Open(storage::Store* store,
                                                               const Clock* clock,
                                                               const CoordinatorOptions& options) {
  LROD_RETURN_IF_ERROR(options.Validate());
  std::unique_ptr<Coordinator> c(new Coordinator(store, clock, options));
  LROD_RETURN_IF_ERROR(c->Recover());
  if (options.background_threads) {
    c->reaper_ = std::thread([p = c.get()] { p->ReaperLoop(); });
    c->global_thread_ = std::thread([p = c.get()] { p->GlobalLoop(); });
  }
  return c;
}

Coordinator::~Coordinator() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  changed_.notify_all();
  if (reaper_.joinable()) reaper_.join();
  if (global_thread_.joinable()) global_thread_.join();
}

absl::Status Coordinator::Recover() {
  std::lock_guard<std::mutex> lock(mu_);
  LROD_ASSIGN_OR_RETURN(std::optional<v1::CoordinatorMeta> meta,
                        ReadRecord<v1::CoordinatorMeta>(*store_, Table::kMeta, keys::Meta()));
  if (meta.has_value()) meta_ = *meta;
  if (meta_.next_job_id() == 0) meta_.set_next_job_id(1);
  if (meta_.next_task_id() == 0) meta_.set_next_task_id(1);
  if (meta_.next_worker_id() == 0) meta_.set_next_worker_id(1);
  if (meta_.next_object_id() == 0) meta_.set_next_object_id(1);

  absl::Status parse_error;
  LROD_RETURN_IF_ERROR(store_->Scan(Table::kJobs, "", "", [&](std::string_view key, std::string_view value) {
    absl::StatusOr<v1::JobRecord> job = ParseRecord<v1::JobRecord>(value, "jobs", key);
    if (!job.ok()) {
      parse_error = job.status();
      return false;
    }
    jobs_[job->job_id()].record = *job;
    return true;
  }));
  LROD_RETURN_IF_ERROR(parse_error);
  WriteBatch batch;
  LROD_RETURN_IF_ERROR(store_->Scan(Table::kTasks, "", "", [&](std::string_view key, std::string_view value) {
    absl::StatusOr<v1::TaskRecord> task = ParseRecord<v1::TaskRecord>(value, "tasks", key);
    if (!task.ok()) {
      parse_error = task.status();
      return false;
    }
    // A lease from before the restart: its worker may still be computing, but the coordinator
    // no longer tracks it. Queue the task again under a new epoch, so that worker's commit is
    // refused as stale; the retry budget is not charged.
    if (task->state() == v1::TASK_STATE_LEASED) {
      task->set_state(v1::TASK_STATE_QUEUED);
      task->set_epoch(task->epoch() + 1);
      task->set_worker_id(0);
      task->set_lease_deadline_ms(0);
      PutTaskLocked(*task, batch);
    }
    auto job = jobs_.find(task->job_id());
    if (job != jobs_.end()) job->second.task_ids.push_back(task->task_id());
    tasks_[task->task_id()] = *task;
    return true;
  }));
  LROD_RETURN_IF_ERROR(parse_error);
  const bool requeued = !batch.empty();
  LROD_RETURN_IF_ERROR(store_->Write(batch));
  if (requeued) LROD_FAULT_POINT("recover.requeued");
  for (auto& [id, job] : jobs_) {
    std::sort(job.task_ids.begin(), job.task_ids.end());
    if (Finished(job.record.state())) continue;
    for (uint64_t task_id : job.task_ids) {
      if (tasks_[task_id].state() == v1::TASK_STATE_QUEUED) queue_.push_back(task_id);
    }
    // A following job's tasks for sequences whose ingest stored them just before the crash,
    // and the end of an ingest that finished then.
    const std::vector<std::string> awaiting(job.record.awaiting_streams().begin(),
                                            job.record.awaiting_streams().end());
    for (const std::string& stream : awaiting) {
      absl::StatusOr<uint64_t> finished = IngestsFinished(stream);
      if (!finished.ok()) {  // not fatal: the job keeps awaiting, and the next ingest ends it
        spdlog::warn("job {} following stream '{}': {}", id, stream, std::string(finished.status().message()));
      }
      const bool ended = finished.ok() && EndsAwaiting(job, stream, *finished);
      if (absl::Status s = FollowIngestLocked(job, stream, ended); !s.ok()) {
        spdlog::warn("job {} following stream '{}': {}", id, stream, std::string(s.message()));  // not fatal
      }
    }
    MaybeScheduleGlobalLocked(job);
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// Records

void Coordinator::PutTaskLocked(const v1::TaskRecord& task, WriteBatch& batch) const {
  batch.Put(Table::kTasks, keys::Task(task.job_id(), task.task_id()), task.SerializeAsString());
}

void Coordinator::PutJobLocked(JobState& job, WriteBatch& batch) {
  ++job.version;
  batch.Put(Table::kJobs, keys::Job(job.record.job_id()), job.record.SerializeAsString());
}

void Coordinator::PutMetaLocked(WriteBatch& batch) const {
  batch.Put(Table::kMeta, keys::Meta(), meta_.SerializeAsString());
}

v1::JobStatus Coordinator::StatusLocked(const JobState& job) const {
  const v1::JobRecord& r = job.record;
  v1::JobStatus s;
  s.set_job_id(r.job_id());
  s.set_state(r.state());
  for (const auto& stream : r.streams()) s.add_streams(stream);
  s.set_constraints(r.constraints());
  s.set_global_constraints(r.global_constraints());
  s.set_tasks_total(r.tasks_total());
  s.set_error(r.error());
  s.set_created_ms(r.created_ms());
  s.set_finished_ms(r.finished_ms());
  s.set_objects(r.objects());
  s.set_frames(r.frames());
  s.set_global_seconds(r.global_seconds());
  if (!Finished(r.state())) {
    for (const auto& stream : r.awaiting_streams()) s.add_awaiting_streams(stream);
  }
  for (uint64_t id : job.task_ids) {
    const v1::TaskRecord& t = tasks_.at(id);
    // One task per sequence, or one over all of a stream's sequences for `visual`.
    s.set_sequences(s.sequences() + t.sequence_ids_size());
    switch (t.state()) {
      case v1::TASK_STATE_QUEUED: s.set_tasks_queued(s.tasks_queued() + 1); break;
      case v1::TASK_STATE_LEASED: s.set_tasks_leased(s.tasks_leased() + 1); break;
      case v1::TASK_STATE_DONE: s.set_tasks_done(s.tasks_done() + 1); break;
      case v1::TASK_STATE_FAILED: s.set_tasks_failed(s.tasks_failed() + 1); break;
      default: break;
    }
  }
  // Stage figures of the done tasks were folded into the job record as they completed.
  s.set_partial_models(r.partial_models());
  s.set_candidates(r.candidates());
  s.set_local_seconds(r.local_seconds());
  s.set_local_csg_seconds(r.local_csg_seconds());
  s.set_candidate_seconds(r.candidate_seconds());
  discovery::ConstraintCounters counters = wire::FromProto(r.local_counters());
  counters.Merge(wire::FromProto(r.global_counters()));
  for (const auto& [name, n] : counters.EvaluationsByName()) (*s.mutable_evaluations())[name] = n;
  return s;
}

// ---------------------------------------------------------------------------------------------
// Jobs

absl::StatusOr<uint64_t> Coordinator::SubmitJob(const v1::SubmitJobRequest& request) {
  if (request.streams().empty()) return absl::InvalidArgumentError("a job needs at least one stream");
  // The job's effective configuration, validated here so workers never see a bad one.
  nlohmann::json config = nlohmann::json::object();
  if (!request.config_json().empty()) {
    try {
      config = nlohmann::json::parse(request.config_json());
    } catch (const nlohmann::json::exception& e) {
      return absl::InvalidArgumentError(absl::StrCat("configuration: ", e.what()));
    }
  }
  LROD_ASSIGN_OR_RETURN(pipeline::PipelineOptions options, pipeline::OptionsFromJson(config));
  if (!request.constraints().empty()) options.local.expression = request.constraints();
  if (!request.global_constraints().empty()) options.global.expression = request.global_constraints();
  const auto& registry = discovery::ConstraintRegistry::Builtin();
  auto local = discovery::BoundExpression::Parse(options.local.expression, registry,
                                                 options.local.constraint_options);
  if (!local.ok()) return absl::InvalidArgumentError(absl::StrCat("constraints: ", local.status().message()));
  {
    auto global = discovery::BoundExpression::Parse(options.global.expression, registry,
                                                    options.global.constraint_options);
    if (!global.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("global constraints: ", global.status().message()));
    }
  }
  LROD_RETURN_IF_ERROR(options.Validate());

  // The closed sequences of every stream, in stream order then sequence order: one task each,
  // or one task per stream when the local expression does not sequence (e.g. `visual`).
  const bool sequenced = pipeline::ExpressionUsesSeq(*local);
  if (request.follow() && !sequenced) {
    return absl::InvalidArgumentError(absl::StrCat(
        "follow needs a sequenced local expression (with seq); '", options.local.expression,
        "' makes one task of a whole stream, which cannot start before the stream is complete"));
  }
  struct Pending {
    std::string stream;
    uint32_t ordinal;
    std::vector<uint64_t> sequence_ids;
    uint64_t frames = 0;
  };
  std::vector<Pending> sequences;
  std::set<std::string> seen;
  for (int k = 0; k < request.streams_size(); ++k) {
    const std::string& stream = request.streams(k);
    if (!seen.insert(stream).second) {
      return absl::InvalidArgumentError(absl::StrCat("stream '", stream, "' is named twice"));
    }
    if (request.follow()) {
      // Its sequences are taken under the lock below, with those the ingest closes later.
      LROD_RETURN_IF_ERROR(ValidStreamName(stream));
      continue;
    }
    LROD_ASSIGN_OR_RETURN(std::optional<v1::StreamRecord> record,
                          ReadRecord<v1::StreamRecord>(*store_, Table::kStreams, keys::Stream(stream)));
    if (!record.has_value()) return absl::NotFoundError(absl::StrCat("no stream '", stream, "'"));
    absl::Status parse_error;
    LROD_RETURN_IF_ERROR(store_->ScanPrefix(
        Table::kSequences, keys::SequencePrefix(stream), [&](std::string_view key, std::string_view value) {
          absl::StatusOr<v1::SequenceRecord> seq = ParseRecord<v1::SequenceRecord>(value, "sequences", key);
          if (!seq.ok()) {
            parse_error = seq.status();
            return false;
          }
          if (!seq->closed()) return true;
          if (sequenced || sequences.empty() || sequences.back().stream != stream) {
            sequences.push_back({stream, static_cast<uint32_t>(k), {}, 0});
          }
          sequences.back().sequence_ids.push_back(seq->sequence_id());
          sequences.back().frames += seq->frames();
          return true;
        }));
    LROD_RETURN_IF_ERROR(parse_error);
  }
  if (sequences.empty() && !request.follow()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "streams ", absl::StrJoin(request.streams(), ","), " have no complete sequence yet"));
  }

  std::lock_guard<std::mutex> lock(mu_);
  const uint64_t job_id = meta_.next_job_id();
  meta_.set_next_job_id(job_id + 1);
  JobState job;
  v1::JobRecord& r = job.record;
  r.set_job_id(job_id);
  r.set_state(v1::JOB_STATE_QUEUED);
  for (const auto& s : request.streams()) r.add_streams(s);
  r.set_constraints(options.local.expression);
  r.set_global_constraints(options.global.expression);
  r.set_config_json(nlohmann::json(options).dump());
  r.set_max_attempts(request.max_attempts() > 0 ? request.max_attempts() : options_.default_max_attempts);
  r.set_tasks_total(sequences.size());
  r.set_created_ms(clock_->NowMs());
  WriteBatch batch;
  std::vector<v1::TaskRecord> created;
  uint64_t frames = 0;
  for (const Pending& p : sequences) {
    v1::TaskRecord t;
    t.set_task_id(meta_.next_task_id());
    meta_.set_next_task_id(t.task_id() + 1);
    t.set_job_id(job_id);
    t.set_stream(p.stream);
    for (uint64_t id : p.sequence_ids) t.add_sequence_ids(id);
    t.set_frames(p.frames);
    t.set_state(v1::TASK_STATE_QUEUED);
    t.set_stream_ordinal(p.ordinal);
    frames += p.frames;
    PutTaskLocked(t, batch);
    created.push_back(std::move(t));
  }
  r.set_frames(frames);
  const uint64_t first_task_id = created.empty() ? meta_.next_task_id() : created.front().task_id();
  if (request.follow()) {
    for (const auto& s : request.streams()) {
      r.add_awaiting_streams(s);
      absl::StatusOr<uint64_t> finished = IngestsFinished(s);
      if (!finished.ok()) {
        meta_.set_next_job_id(job_id);
        meta_.set_next_task_id(first_task_id);
        return finished.status();
      }
      (*r.mutable_ingests_finished_at_submit())[s] = *finished;
    }
    for (int k = 0; k < request.streams_size(); ++k) {
      absl::Status covered = CoverClosedSequencesLocked(job, request.streams(k), k, batch, created);
      if (!covered.ok()) {
        meta_.set_next_job_id(job_id);
        meta_.set_next_task_id(first_task_id);
        return covered;
      }
    }
  }
  PutJobLocked(job, batch);
  PutMetaLocked(batch);
  absl::Status written = store_->Write(batch);
  if (!written.ok()) {
    meta_.set_next_job_id(job_id);  // nothing was stored; ids are reused
    meta_.set_next_task_id(first_task_id);
    return written;
  }
  LROD_FAULT_POINT("submit.stored");
  const size_t num_created = created.size();
  QueueStoredTasksLocked(job, created);
  spdlog::info("job {}: {} tasks over {} kept frames of {}{}", job_id, num_created, job.record.frames(),
               absl::StrJoin(request.streams(), ","), request.follow() ? ", following their ingest" : "");
  JobState& stored = jobs_[job_id] = std::move(job);
  MaybeScheduleGlobalLocked(stored);
  changed_.notify_all();
  return job_id;
}

void Coordinator::QueueStoredTasksLocked(JobState& job, std::vector<v1::TaskRecord>& created) {
  for (auto& t : created) {
    job.task_ids.push_back(t.task_id());
    queue_.push_back(t.task_id());
    tasks_[t.task_id()] = std::move(t);
  }
  created.clear();
}

absl::Status Coordinator::CoverClosedSequencesLocked(JobState& job, const std::string& stream,
                                                     uint32_t ordinal, WriteBatch& batch,
                                                     std::vector<v1::TaskRecord>& created) {
  std::set<uint64_t> covered;
  for (uint64_t id : job.task_ids) {
    const v1::TaskRecord& t = tasks_.at(id);
    if (t.stream() == stream) covered.insert(t.sequence_ids().begin(), t.sequence_ids().end());
  }
  for (const v1::TaskRecord& t : created) {
    if (t.stream() == stream) covered.insert(t.sequence_ids().begin(), t.sequence_ids().end());
  }
  // A stream closes its sequences in id order, so those not covered yet come after the last
  // covered one: each close reads only the stream's newest sequences, not all of them.
  const uint64_t first = covered.empty() ? 0 : *covered.rbegin() + 1;
  const std::string prefix = keys::SequencePrefix(stream);
  absl::Status parse_error;
  LROD_RETURN_IF_ERROR(store_->Scan(
      Table::kSequences, keys::Sequence(stream, first), "", [&](std::string_view key, std::string_view value) {
        if (key.substr(0, prefix.size()) != prefix) return false;
        absl::StatusOr<v1::SequenceRecord> seq = ParseRecord<v1::SequenceRecord>(value, "sequences", key);
        if (!seq.ok()) {
          parse_error = seq.status();
          return false;
        }
        if (!seq->closed() || covered.count(seq->sequence_id()) > 0) return true;
        v1::TaskRecord t;
        t.set_task_id(meta_.next_task_id());
        meta_.set_next_task_id(t.task_id() + 1);
        t.set_job_id(job.record.job_id());
        t.set_stream(stream);
        t.add_sequence_ids(seq->sequence_id());
        t.set_frames(seq->frames());
        t.set_state(v1::TASK_STATE_QUEUED);
        t.set_stream_ordinal(ordinal);
        job.record.set_tasks_total(job.record.tasks_total() + 1);
        job.record.set_frames(job.record.frames() + seq->frames());
        PutTaskLocked(t, batch);
        created.push_back(std::move(t));
        return true;
      }));
  return parse_error;
}

absl::Status Coordinator::FollowIngestLocked(JobState& job, const std::string& stream, bool finished) {
  const auto& streams = job.record.streams();
  const auto at = std::find(streams.begin(), streams.end(), stream);
  if (at == streams.end()) return absl::OkStatus();
  const v1::JobRecord before = job.record;
  const uint64_t first_task_id = meta_.next_task_id();
  WriteBatch batch;
  std::vector<v1::TaskRecord> created;
  LROD_RETURN_IF_ERROR(CoverClosedSequencesLocked(job, stream, static_cast<uint32_t>(at - streams.begin()),
                                                  batch, created));
  bool stopped_awaiting = false;
  if (finished) {
    auto* awaiting = job.record.mutable_awaiting_streams();
    for (int k = 0; k < awaiting->size(); ++k) {
      if (awaiting->Get(k) != stream) continue;
      awaiting->erase(awaiting->begin() + k);
      stopped_awaiting = true;
      break;
    }
  }
  if (created.empty() && !stopped_awaiting) return absl::OkStatus();
  PutJobLocked(job, batch);
  PutMetaLocked(batch);
  if (absl::Status written = store_->Write(batch); !written.ok()) {
    job.record = before;  // nothing was stored: the next commit of the ingest, or Recover, retries
    meta_.set_next_task_id(first_task_id);
    return written;
  }
  LROD_FAULT_POINT("follow.stored");
  if (!created.empty()) {
    spdlog::info("job {}: {} more tasks from the ingest of {}", job.record.job_id(), created.size(), stream);
  }
  QueueStoredTasksLocked(job, created);
  MaybeScheduleGlobalLocked(job);
  changed_.notify_all();
  return absl::OkStatus();
}

absl::StatusOr<uint64_t> Coordinator::IngestsFinished(const std::string& stream) const {
  LROD_ASSIGN_OR_RETURN(std::optional<v1::StreamRecord> record,
                        ReadRecord<v1::StreamRecord>(*store_, Table::kStreams, keys::Stream(stream)));
  return record.has_value() ? record->ingests_finished() : 0;
}

bool Coordinator::EndsAwaiting(const JobState& job, const std::string& stream, uint64_t ingests_finished) {
  const auto& at_submit = job.record.ingests_finished_at_submit();
  const auto before = at_submit.find(stream);
  return ingests_finished > (before == at_submit.end() ? 0 : before->second);
}

void Coordinator::IngestCommitted(const std::string& stream, std::optional<uint64_t> ingests_finished) {
  std::lock_guard<std::mutex> lock(mu_);
  for (auto& [id, job] : jobs_) {
    if (Finished(job.record.state())) continue;
    const auto& awaiting = job.record.awaiting_streams();
    if (std::find(awaiting.begin(), awaiting.end(), stream) == awaiting.end()) continue;
    // An ingest that finished before the job was submitted (its write landed before the job
    // read the count) is not the one the job awaits: the same test as Recover's.
    const bool ended = ingests_finished.has_value() && EndsAwaiting(job, stream, *ingests_finished);
    // The frames are stored whatever happens here: the ingest does not fail for a job. The job
    // keeps awaiting the stream; its next commit, or Recover, tries again.
    if (absl::Status s = FollowIngestLocked(job, stream, ended); !s.ok()) {
      spdlog::warn("job {} following stream '{}': {}", id, stream, std::string(s.message()));
    }
  }
}

absl::StatusOr<v1::JobStatus> Coordinator::GetJob(uint64_t job_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = jobs_.find(job_id);
  if (it == jobs_.end()) return absl::NotFoundError(absl::StrCat("no job ", job_id));
  return StatusLocked(it->second);
}

absl::StatusOr<v1::JobStatus> Coordinator::WaitForJob(uint64_t job_id, uint64_t* version,
                                                      int64_t timeout_ms) const {
  std::unique_lock<std::mutex> lock(mu_);
  auto it = jobs_.find(job_id);
  if (it == jobs_.end()) return absl::NotFoundError(absl::StrCat("no job ", job_id));
  const JobState& job = it->second;
  changed_.wait_for(lock, std::chrono::milliseconds(timeout_ms),
                    [&] { return stopping_ || job.version != *version; });
  *version = job.version;
  return StatusLocked(job);
}

absl::StatusOr<v1::JobStatus> Coordinator::CancelJob(uint64_t job_id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = jobs_.find(job_id);
  if (it == jobs_.end()) return absl::NotFoundError(absl::StrCat("no job ", job_id));
  JobState& job = it->second;
  if (Finished(job.record.state())) {
    return absl::FailedPreconditionError(absl::StrCat("job ", job_id, " has already finished"));
  }
  WriteBatch batch;
  for (uint64_t id : job.task_ids) {
    v1::TaskRecord& t = tasks_[id];
    if (t.state() == v1::TASK_STATE_QUEUED || t.state() == v1::TASK_STATE_LEASED) {
      t.set_state(v1::TASK_STATE_CANCELLED);
      PutTaskLocked(t, batch);
    }
  }
  job.record.set_state(v1::JOB_STATE_CANCELLED);
  job.record.set_finished_ms(clock_->NowMs());
  PutJobLocked(job, batch);
  LROD_RETURN_IF_ERROR(store_->Write(batch));
  std::erase_if(queue_, [&](uint64_t id) { return tasks_[id].job_id() == job_id; });
  changed_.notify_all();
  return StatusLocked(job);
}

std::vector<v1::JobStatus> Coordinator::ListJobs() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<v1::JobStatus> out;
  for (const auto& [id, job] : jobs_) out.push_back(StatusLocked(job));
  return out;
}

// ---------------------------------------------------------------------------------------------
// Workers and tasks

absl::StatusOr<v1::RegisterWorkerReply> Coordinator::RegisterWorker(const v1::RegisterWorkerRequest& request) {
  std::lock_guard<std::mutex> lock(mu_);
  v1::RegisterWorkerReply reply;
  reply.set_worker_id(meta_.next_worker_id());
  reply.set_incarnation(meta_.incarnation() + 1);
  meta_.set_next_worker_id(reply.worker_id() + 1);
  meta_.set_incarnation(reply.incarnation());
  WriteBatch batch;
  PutMetaLocked(batch);
  LROD_RETURN_IF_ERROR(store_->Write(batch));
  workers_[reply.worker_id()] = {reply.incarnation(), request.name()};
  reply.set_lease_seconds(static_cast<uint32_t>(std::max<int64_t>(1, options_.lease_ms / 1000)));
  return reply;
}

absl::Status Coordinator::CheckWorkerLocked(const v1::WorkerIdentity& worker) const {
  auto it = workers_.find(worker.worker_id());
  if (it == workers_.end() || it->second.incarnation != worker.incarnation()) {
    return absl::UnauthenticatedError(absl::StrCat(
        "worker ", worker.worker_id(), " incarnation ", worker.incarnation(),
        " is not registered with this coordinator: register again"));
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::LeaseTaskReply> Coordinator::LeaseTask(const v1::WorkerIdentity& worker) {
  std::lock_guard<std::mutex> lock(mu_);
  LROD_RETURN_IF_ERROR(CheckWorkerLocked(worker));
  if (!leasing_) return absl::FailedPreconditionError("the coordinator is shutting down: no new leases");
  v1::LeaseTaskReply reply;
  while (!queue_.empty()) {
    const uint64_t task_id = queue_.front();
    v1::TaskRecord& t = tasks_[task_id];
    JobState& job = jobs_[t.job_id()];
    if (t.state() != v1::TASK_STATE_QUEUED || Finished(job.record.state())) {
      queue_.pop_front();
      continue;
    }
    v1::TaskRecord leased = t;
    leased.set_state(v1::TASK_STATE_LEASED);
    leased.set_epoch(t.epoch() + 1);
    leased.set_worker_id(worker.worker_id());
    leased.set_lease_deadline_ms(clock_->NowMs() + options_.lease_ms);
    WriteBatch batch;
    PutTaskLocked(leased, batch);
    const bool first_lease = job.record.state() == v1::JOB_STATE_QUEUED;
    if (first_lease) {
      job.record.set_state(v1::JOB_STATE_RUNNING);
      PutJobLocked(job, batch);
    }
    // Durable before the worker hears of it: after a restart the epoch only grows.
    absl::Status written = store_->Write(batch);
    if (!written.ok()) {
      if (first_lease) job.record.set_state(v1::JOB_STATE_QUEUED);
      return written;
    }
    LROD_FAULT_POINT("lease.stored");
    queue_.pop_front();
    t = leased;
    spdlog::info("task {} (job {}): leased to worker {}, epoch {}", t.task_id(), t.job_id(), t.worker_id(), t.epoch());
    if (!first_lease) ++job.version;
    changed_.notify_all();

    absl::StatusOr<std::optional<v1::StreamRecord>> stream =
        ReadRecord<v1::StreamRecord>(*store_, Table::kStreams, keys::Stream(t.stream()));
    if (!stream.ok()) return stream.status();
    v1::TaskAssignment& a = *reply.mutable_task();
    a.set_task_id(t.task_id());
    a.set_job_id(t.job_id());
    a.set_epoch(t.epoch());
    a.set_stream(t.stream());
    *a.mutable_sequence_ids() = t.sequence_ids();
    a.set_frames(t.frames());
    if (stream->has_value()) *a.mutable_intrinsics() = (*stream)->intrinsics();
    a.set_constraints(job.record.constraints());
    a.set_config_json(job.record.config_json());
    a.set_lease_deadline_ms(t.lease_deadline_ms());
    a.set_stream_ordinal(t.stream_ordinal());
    return reply;
  }
  reply.set_retry_after_ms(options_.idle_retry_ms);
  return reply;
}

absl::StatusOr<v1::HeartbeatReply> Coordinator::Heartbeat(const v1::HeartbeatRequest& request) {
  std::lock_guard<std::mutex> lock(mu_);
  LROD_RETURN_IF_ERROR(CheckWorkerLocked(request.worker()));
  v1::HeartbeatReply reply;
  const int64_t deadline = clock_->NowMs() + options_.lease_ms;
  for (const v1::TaskLease& lease : request.leases()) {
    auto it = tasks_.find(lease.task_id());
    if (it != tasks_.end() && it->second.state() == v1::TASK_STATE_LEASED &&
        it->second.epoch() == lease.epoch() && it->second.worker_id() == request.worker().worker_id()) {
      // Deadlines live in memory only: after a restart every lease is void anyway.
      it->second.set_lease_deadline_ms(deadline);
      *reply.add_renewed() = lease;
    } else {
      *reply.add_lost() = lease;
    }
  }
  reply.set_lease_deadline_ms(deadline);
  return reply;
}

absl::StatusOr<v1::TaskRecord*> Coordinator::LeasedTaskLocked(const v1::WorkerIdentity& worker,
                                                               const v1::TaskLease& lease) {
  auto it = tasks_.find(lease.task_id());
  if (it == tasks_.end()) return absl::NotFoundError(absl::StrCat("no task ", lease.task_id()));
  v1::TaskRecord& t = it->second;
  if (t.epoch() != lease.epoch()) {
    return absl::AbortedError(absl::StrCat("task ", t.task_id(), ": lease epoch ", lease.epoch(),
                                           " is stale (current epoch ", t.epoch(), ")"));
  }
  if (t.state() != v1::TASK_STATE_LEASED || t.worker_id() != worker.worker_id()) {
    return absl::AbortedError(absl::StrCat("task ", t.task_id(), " is not leased to worker ",
                                           worker.worker_id()));
  }
  return &t;
}

absl::Status Coordinator::ReadSequence(const v1::WorkerIdentity& worker, const v1::TaskLease& lease,
                                       const std::function<bool(const v1::FrameData&)>& send) const {
  std::vector<std::string> prefixes;
  {
    std::lock_guard<std::mutex> lock(mu_);
    LROD_RETURN_IF_ERROR(CheckWorkerLocked(worker));
    LROD_ASSIGN_OR_RETURN(v1::TaskRecord * task,
                          const_cast<Coordinator*>(this)->LeasedTaskLocked(worker, lease));
    for (uint64_t id : task->sequence_ids()) prefixes.push_back(keys::FramePrefix(task->stream(), id));
  }
  absl::Status status;
  bool cancelled = false;
  for (const std::string& prefix : prefixes) {
  LROD_RETURN_IF_ERROR(store_->ScanPrefix(Table::kFrames, prefix, [&](std::string_view key, std::string_view value) {
    absl::StatusOr<v1::FrameData> frame = ParseRecord<v1::FrameData>(value, "frames", key);
    if (!frame.ok()) {
      status = frame.status();
      return false;
    }
    if (!send(*frame)) {
      cancelled = true;
      return false;
    }
    return true;
  }));
  if (cancelled) return absl::CancelledError("the worker stopped reading");
  LROD_RETURN_IF_ERROR(status);
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::CompleteTaskReply> Coordinator::CompleteTask(const v1::CompleteTaskRequest& request) {
  // Validate the payload before taking the lock: it can be megabytes.
  v1::LocalResultData result = request.result();
  for (const v1::PartialModelData& pm : result.partial_models()) {
    absl::StatusOr<discovery::PartialModel> parsed = wire::FromProto(pm);
    if (!parsed.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("task ", request.lease().task_id(), ": partial model ",
                                                     pm.id(), ": ", parsed.status().message()));
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  LROD_RETURN_IF_ERROR(CheckWorkerLocked(request.worker()));
  auto it = tasks_.find(request.lease().task_id());
  if (it == tasks_.end()) return absl::NotFoundError(absl::StrCat("no task ", request.lease().task_id()));
  v1::TaskRecord& t = it->second;
  if (t.epoch() != request.lease().epoch()) {
    return absl::AbortedError(absl::StrCat("task ", t.task_id(), ": result under lease epoch ",
                                           request.lease().epoch(), " refused: the current epoch is ",
                                           t.epoch()));
  }
  v1::CompleteTaskReply reply;
  if (t.state() == v1::TASK_STATE_DONE) {
    reply.set_duplicate(true);  // the same lease committed twice: acknowledged, dropped
    return reply;
  }
  if (t.state() != v1::TASK_STATE_LEASED) {
    return absl::AbortedError(absl::StrCat("task ", t.task_id(), " is ",
                                           v1::TaskState_Name(t.state()), ": result refused"));
  }
  WriteBatch batch;
  // The points go to their own table: the global step then scans the descriptors alone.
  for (v1::PartialModelData& pm : *result.mutable_partial_models()) {
    pm.set_stream(t.stream());
    batch.Put(Table::kPartialModels, keys::PartialModel(t.job_id(), pm.id()), pm.model().SerializeAsString());
    pm.clear_model();
    pm.set_model_stored_apart(true);
  }
  JobState& job = jobs_[t.job_id()];
  v1::TaskRecord done = t;
  done.set_state(v1::TASK_STATE_DONE);
  done.set_lease_deadline_ms(0);
  v1::TaskResultRecord stored;
  stored.set_task_id(t.task_id());
  stored.set_epoch(t.epoch());
  *stored.mutable_result() = std::move(result);
  const v1::JobRecord before = job.record;
  v1::JobRecord& r = job.record;
  r.set_partial_models(r.partial_models() + stored.result().partial_models_size());
  r.set_candidates(r.candidates() + stored.result().candidates());
  r.set_local_seconds(r.local_seconds() + stored.result().local_seconds());
  r.set_local_csg_seconds(r.local_csg_seconds() + stored.result().csg_seconds());
  r.set_candidate_seconds(r.candidate_seconds() + stored.result().candidate_seconds());
  discovery::ConstraintCounters counters = wire::FromProto(r.local_counters());
  counters.Merge(wire::FromProto(stored.result().counters()));
  wire::ToProto(counters, r.mutable_local_counters());
  batch.Put(Table::kTaskResults, keys::Task(t.job_id(), t.task_id()), stored.SerializeAsString());
  PutTaskLocked(done, batch);
  PutJobLocked(job, batch);
  LROD_FAULT_POINT("complete_task.before_write");
  absl::Status written = store_->Write(batch);
  if (!written.ok()) {
    job.record = before;
    return written;
  }
  LROD_FAULT_POINT("complete_task.stored");
  t = done;
  spdlog::info("task {} (job {}): done, {} partial models", t.task_id(), t.job_id(),
               stored.result().partial_models_size());
  MaybeScheduleGlobalLocked(job);
  changed_.notify_all();
  return reply;
}

absl::Status Coordinator::FailTask(const v1::FailTaskRequest& request) {
  std::lock_guard<std::mutex> lock(mu_);
  LROD_RETURN_IF_ERROR(CheckWorkerLocked(request.worker()));
  LROD_ASSIGN_OR_RETURN(v1::TaskRecord * task, LeasedTaskLocked(request.worker(), request.lease()));
  WriteBatch batch;
  v1::TaskRecord before = *task;
  FailAttemptLocked(*task, absl::StrCat("worker ", request.worker().worker_id(), ": ", request.error()),
                    request.retryable(), batch);
  absl::Status written = store_->Write(batch);
  if (!written.ok()) *task = before;
  changed_.notify_all();
  return written;
}

void Coordinator::FailAttemptLocked(v1::TaskRecord& task, const std::string& error, bool retryable,
                                    WriteBatch& batch) {
  JobState& job = jobs_[task.job_id()];
  task.set_failures(task.failures() + 1);
  task.set_last_error(error);
  task.set_worker_id(0);
  task.set_lease_deadline_ms(0);
  if (!retryable || task.failures() >= job.record.max_attempts()) {
    task.set_state(v1::TASK_STATE_FAILED);
    PutTaskLocked(task, batch);
    FailJobLocked(job,
                  absl::StrCat("task ", task.task_id(), " (stream '", task.stream(), "', sequence ",
                               absl::StrJoin(task.sequence_ids(), ","), ") failed after ", task.failures(),
                               task.failures() == 1 ? " attempt" : " attempts", ": ", error),
                  batch);
    return;
  }
  task.set_state(v1::TASK_STATE_QUEUED);
  PutTaskLocked(task, batch);
  queue_.push_back(task.task_id());
  ++job.version;
}

void Coordinator::FailJobLocked(JobState& job, const std::string& error, WriteBatch& batch) {
  if (Finished(job.record.state())) return;
  spdlog::error("job {}: FAILED: {}", job.record.job_id(), error);
  job.record.set_state(v1::JOB_STATE_FAILED);
  job.record.set_error(error);
  job.record.set_finished_ms(clock_->NowMs());
  for (uint64_t id : job.task_ids) {
    v1::TaskRecord& t = tasks_[id];
    if (t.state() == v1::TASK_STATE_QUEUED || t.state() == v1::TASK_STATE_LEASED) {
      t.set_state(v1::TASK_STATE_CANCELLED);
      PutTaskLocked(t, batch);
    }
  }
  PutJobLocked(job, batch);
}

void Coordinator::ExpireLeases() {
  std::lock_guard<std::mutex> lock(mu_);
  const int64_t now = clock_->NowMs();
  WriteBatch batch;
  std::vector<std::pair<uint64_t, v1::TaskRecord>> before;
  for (auto& [id, t] : tasks_) {
    if (t.state() != v1::TASK_STATE_LEASED || t.lease_deadline_ms() > now) continue;
    before.emplace_back(id, t);
    spdlog::warn("task {}: lease expired (worker {} stopped renewing it)", id, t.worker_id());
    FailAttemptLocked(t, absl::StrCat("lease expired: worker ", t.worker_id(),
                                      " stopped renewing it"), true, batch);
  }
  if (batch.empty()) return;
  if (!store_->Write(batch).ok()) {
    for (auto& [id, t] : before) tasks_[id] = t;  // try again on the next round
    return;
  }
  LROD_FAULT_POINT("expire.stored");
  changed_.notify_all();
}

void Coordinator::StopLeasing() {
  std::lock_guard<std::mutex> lock(mu_);
  leasing_ = false;
}

absl::Status Coordinator::Flush() { return store_->Flush(); }

void Coordinator::ReaperLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    changed_.wait_for(lock, std::chrono::milliseconds(250), [&] { return stopping_; });
    if (stopping_) break;
    lock.unlock();
    ExpireLeases();
    lock.lock();
  }
}

// ---------------------------------------------------------------------------------------------
// The global step

void Coordinator::MaybeScheduleGlobalLocked(JobState& job) {
  if (Finished(job.record.state()) || job.global_pending) return;
  if (job.record.awaiting_streams_size() > 0) return;  // a following job takes more tasks yet
  for (uint64_t id : job.task_ids) {
    if (tasks_[id].state() != v1::TASK_STATE_DONE) return;
  }
  job.global_pending = true;
  global_queue_.push_back(job.record.job_id());
  changed_.notify_all();
}

void Coordinator::GlobalLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    changed_.wait(lock, [&] { return stopping_ || !global_queue_.empty(); });
    if (stopping_) break;
    lock.unlock();
    RunPendingGlobalSteps();
    lock.lock();
  }
}

void Coordinator::RunPendingGlobalSteps() {
  std::lock_guard<std::mutex> one_at_a_time(global_mu_);
  for (;;) {
    uint64_t job_id = 0;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (global_queue_.empty() || stopping_) return;
      job_id = global_queue_.front();
      global_queue_.pop_front();
    }
    absl::Status status = RunGlobalStep(job_id);
    std::lock_guard<std::mutex> lock(mu_);
    JobState& job = jobs_[job_id];
    job.global_pending = false;
    if (!status.ok() && !Finished(job.record.state())) {
      WriteBatch batch;
      FailJobLocked(job, absl::StrCat("global step: ", status.message()), batch);
      (void)store_->Write(batch);
    }
    changed_.notify_all();
  }
}

absl::Status Coordinator::RunGlobalStep(uint64_t job_id) {
  const auto start = std::chrono::steady_clock::now();
  v1::JobRecord record;
  {
    std::lock_guard<std::mutex> lock(mu_);
    record = jobs_[job_id].record;
  }
  if (Finished(record.state())) return absl::OkStatus();
  spdlog::info("job {}: global step begins", job_id);
  nlohmann::json config;
  try {
    config = nlohmann::json::parse(record.config_json());
  } catch (const nlohmann::json::exception& e) {
    return absl::DataLossError(absl::StrCat("job ", job_id, ": stored configuration: ", e.what()));
  }
  LROD_ASSIGN_OR_RETURN(pipeline::PipelineOptions options, pipeline::OptionsFromJson(config));
  LROD_ASSIGN_OR_RETURN(discovery::BoundExpression theta,
                        discovery::BoundExpression::Parse(options.global.expression,
                                                          discovery::ConstraintRegistry::Builtin(),
                                                          options.global.constraint_options));
  // Every partial model of the job, in id order (the result does not depend on which worker
  // finished first), as descriptors only: memory grows with the compact descriptors, not with
  // the points, which are read one object at a time below.
  const discovery::FeatureOptions features = options.global.Features();
  std::vector<discovery::PartialModel> partials;
  std::map<uint64_t, std::string> stream_of_partial;
  WriteBatch moved;  // points of results stored before partial models had their own table
  absl::Status parse_error;
  LROD_RETURN_IF_ERROR(store_->ScanPrefix(
      Table::kTaskResults, keys::JobPrefix(job_id), [&](std::string_view key, std::string_view value) {
        absl::StatusOr<v1::TaskResultRecord> r = ParseRecord<v1::TaskResultRecord>(value, "task_results", key);
        if (!r.ok()) {
          parse_error = r.status();
          return false;
        }
        for (const v1::PartialModelData& pm : r->result().partial_models()) {
          absl::StatusOr<discovery::PartialModel> parsed = wire::FromProto(pm);
          if (!parsed.ok()) {
            parse_error = absl::Status(parsed.status().code(),
                                       absl::StrCat("job ", job_id, ": stored partial model ", pm.id(), ": ",
                                                    parsed.status().message()));
            return false;
          }
          if (!pm.model_stored_apart()) {
            moved.Put(Table::kPartialModels, keys::PartialModel(job_id, pm.id()), pm.model().SerializeAsString());
          }
          discovery::CompactPartialModel(*parsed, features);
          stream_of_partial[parsed->id] = pm.stream();
          partials.push_back(std::move(*parsed));
        }
        return true;
      }));
  LROD_RETURN_IF_ERROR(parse_error);
  if (!moved.empty()) LROD_RETURN_IF_ERROR(store_->Write(moved));
  std::sort(partials.begin(), partials.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  // Each model's number of points (its descriptor's geometry counts them), for picking the
  // reference of an object before any member's points are read.
  std::vector<size_t> model_points(partials.size());
  for (size_t i = 0; i < partials.size(); ++i) model_points[i] = partials[i].descriptor.features.num_points;
  // The descriptors' features move into the CSG and are freed with it: held once, not twice.
  LROD_ASSIGN_OR_RETURN(discovery::GlobalClustering clustering,
                        discovery::ClusterPartialModelsMovingFeatures(partials, theta, options.global));
  const auto clustered = std::chrono::steady_clock::now();
  for (const discovery::SequenceShift& shift : clustering.sequence_shifts) {
    spdlog::info("job {}: sequence {:x} shifted by {:.2f} {:.2f} {:.2f} m onto earlier visits (odometry drift): {} "
                 "of its partial models lie on earlier ones ({} unshifted)",
                 job_id, shift.sequence_id, shift.metres.x(), shift.metres.y(), shift.metres.z(), shift.supported,
                 shift.supported_unshifted);
  }
  std::map<uint64_t, const discovery::PartialModel*> partial_by_id;
  for (const auto& p : partials) partial_by_id[p.id] = &p;
  // One object per cluster, its partial models' points read from the store when it is built:
  // at most one cluster per thread is in memory. Each object is kept only as its record and its
  // serialized model (object ids are filled in when they are allocated, below). Objects land in
  // cluster order whatever thread built them.
  const size_t num_clusters = clustering.clusters.size();
  std::vector<v1::ObjectRecord> object_records(num_clusters);
  std::vector<std::string> object_models(num_clusters);
  std::vector<absl::Status> build_status(num_clusters);
  auto read_points = [&](uint32_t i) -> absl::StatusOr<discovery::PointModel> {
    const std::string key = keys::PartialModel(job_id, partials[i].id);
    LROD_ASSIGN_OR_RETURN(std::optional<v1::PointModelData> points,
                          ReadRecord<v1::PointModelData>(*store_, Table::kPartialModels, key));
    if (!points.has_value()) {
      return absl::DataLossError(absl::StrCat("job ", job_id, ": the points of partial model ", partials[i].id,
                                              " are missing from partial_models"));
    }
    absl::StatusOr<discovery::PointModel> model = wire::FromProto(*points);
    if (!model.ok()) {
      return absl::DataLossError(absl::StrCat("job ", job_id, ": the points of partial model ", partials[i].id,
                                              ": ", model.status().message()));
    }
    if (model->size() != model_points[i]) {
      return absl::DataLossError(absl::StrCat("job ", job_id, ": partial model ", partials[i].id, " has ",
                                              model->size(), " points, its stored descriptor says ",
                                              model_points[i]));
    }
    // Merged where the global step's sequence alignment put it, as RunGlobalStep does.
    discovery::ShiftPoints(discovery::ShiftOfSequence(clustering.sequence_shifts, partials[i].sequence_id),
                           model->points);
    return model;
  };
  // The members' points are read and merged one at a time (ModelMerger), so a cluster holds its
  // reference, one member and the grid, however many sightings the object has; the reference
  // is MergeModels' (most points, first of equals), so the model is BuildObjectModel's.
  auto build = [&](size_t k) -> absl::Status {
    const std::vector<uint32_t>& cluster = clustering.clusters[k];
    std::vector<const discovery::PartialModel*> members;
    for (uint32_t i : cluster) members.push_back(&partials[i]);
    discovery::ObjectModel object = discovery::ObjectOfMembers(members);
    size_t reference = 0;
    for (size_t j = 1; j < cluster.size(); ++j) {
      if (model_points[cluster[j]] > model_points[cluster[reference]]) reference = j;
    }
    LROD_ASSIGN_OR_RETURN(const discovery::PointModel reference_model, read_points(cluster[reference]));
    discovery::ModelMerger merger(reference_model, options.global.models);
    for (size_t j = 0; j < cluster.size(); ++j) {
      if (j == reference) {
        merger.AddReference();
        continue;
      }
      LROD_ASSIGN_OR_RETURN(const discovery::PointModel part, read_points(cluster[j]));
      merger.Add(part);
    }
    discovery::SetObjectModel(merger.Finish(), object);
    object_records[k] = ToObjectRecord(object, /*object_id=*/0, job_id, partial_by_id, stream_of_partial);
    v1::PointModelData model;
    wire::ToProto(object.model, &model);
    object_models[k] = model.SerializeAsString();
    return absl::OkStatus();
  };
  ParallelFor(num_clusters, static_cast<unsigned>(options.global.threads),
              [&](size_t k) { build_status[k] = build(k); });
  for (const absl::Status& s : build_status) LROD_RETURN_IF_ERROR(s);
  spdlog::info("job {}: global step: {} partial models clustered in {:.2f} s, {} objects built in {:.2f} s", job_id,
               partials.size(), std::chrono::duration<double>(clustered - start).count(), num_clusters,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - clustered).count());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::lock_guard<std::mutex> lock(mu_);
  JobState& job = jobs_[job_id];
  if (Finished(job.record.state())) return absl::OkStatus();  // cancelled meanwhile
  WriteBatch batch;
  const uint64_t first_object_id = meta_.next_object_id();
  for (size_t k = 0; k < num_clusters; ++k) {
    const uint64_t object_id = first_object_id + k;
    v1::ObjectRecord& obj = object_records[k];
    AssignObjectId(object_id, obj);
    for (const v1::Sighting& s : obj.sightings()) {
      batch.Put(Table::kSightings, keys::Sighting(s.stream(), s.first_seen(), object_id), s.SerializeAsString());
    }
    batch.Put(Table::kObjectModels, keys::Object(object_id), std::move(object_models[k]));  // one copy
    batch.Put(Table::kObjects, keys::Object(object_id), obj.SerializeAsString());
  }
  const v1::CoordinatorMeta meta_before = meta_;
  const v1::JobRecord job_before = job.record;
  meta_.set_next_object_id(first_object_id + num_clusters);
  job.record.set_state(v1::JOB_STATE_SUCCEEDED);
  job.record.set_objects(num_clusters);
  job.record.set_first_object_id(first_object_id);
  job.record.set_global_seconds(seconds);
  wire::ToProto(clustering.counters, job.record.mutable_global_counters());
  job.record.set_finished_ms(clock_->NowMs());
  PutJobLocked(job, batch);
  PutMetaLocked(batch);
  LROD_FAULT_POINT("global.before_write");
  absl::Status written = store_->Write(batch);
  if (!written.ok()) {
    meta_ = meta_before;
    job.record = job_before;
    return written;
  }
  LROD_FAULT_POINT("global.stored");
  spdlog::info("job {}: SUCCEEDED, {} objects from {} partial models (global step {:.2f} s)", job_id,
               num_clusters, partials.size(), seconds);
  return written;
}

// ---------------------------------------------------------------------------------------------
// Objects

absl::StatusOr<std::vector<v1::ObjectSummary>> Coordinator::ListObjects(const v1::ObjectFilter& filter) const {
  return ListStoredObjects(*store_, filter);
}

absl::StatusOr<v1::ObjectDetail> Coordinator::GetObject(uint64_t object_id) const {
  return GetStoredObject(*store_, object_id);
}

absl::StatusOr<std::string> Coordinator::ExportObjectPly(uint64_t object_id) const {
  return StoredObjectPly(*store_, object_id);
}

}  // namespace lrod::coordinator
