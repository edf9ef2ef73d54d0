// The client of a running coordinator (DESIGN.md §3, §9): `lrod ingest`, `submit`, `status`,
// `jobs`, `cancel`.

#include <chrono>
#include <cstdio>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "client/cli.h"
#include "discovery/global_step.h"
#include "discovery/local_step.h"
#include "client/cmd_common.h"
#include "client/coordinator_client.h"
#include "client/ingest_client.h"
#include "common/progress.h"
#include "common/status_macros.h"
#include "dataset/open_dataset.h"

namespace lrod::cli {
namespace {

using client::CoordinatorConnection;

// ---------------------------------------------------------------------------------------------
// lrod ingest

struct IngestArgs {
  CoordinatorFlags coordinator;
  std::string stream;
  std::string dataset;
  std::string config_file;
  std::string poses;
  int encode_threads = 2;
  std::string frame_encoding = "raw";
  bool send_all_images = false;
  bool json = false;
};

absl::Status Ingest(const IngestArgs& args) {
  LROD_ASSIGN_OR_RETURN(PipelineConfig config, LoadPipelineConfig(args.config_file));
  DatasetOptions dataset_options = config.options.dataset;
  if (!args.poses.empty()) dataset_options.poses = args.poses;
  LROD_RETURN_IF_ERROR(dataset_options.Validate());

  client::IngestClientOptions options;
  options.stream = args.stream;
  options.motion = config.options.motion;
  options.encode_threads = args.encode_threads;
  options.prefilter = !args.send_all_images;
  if (args.frame_encoding == "png") {
    options.encode.encoding = v1::IMAGE_ENCODING_PNG;
  } else if (args.frame_encoding != "raw") {
    return absl::InvalidArgumentError(
        absl::StrCat("--frame-encoding must be raw or png, got '", args.frame_encoding, "'"));
  }
  if (auto s = options.Validate(); !s.ok()) {
    if (!client::IsValidStreamName(args.stream)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--stream must be 1 to 64 characters of A-Z a-z 0-9 _ . -, got '", args.stream, "'"));
    }
    if (args.encode_threads < 1) {
      return absl::InvalidArgumentError(
          absl::StrCat("--encode-threads must be >= 1, got ", args.encode_threads));
    }
    return s;
  }

  LROD_ASSIGN_OR_RETURN(std::unique_ptr<Dataset> dataset, OpenDataset(args.dataset, dataset_options));
  LROD_ASSIGN_OR_RETURN(CoordinatorConnection connection, args.coordinator.Connect());

  ProgressLine bar;
  auto on_progress = [&](const client::IngestProgress& p) {
    bar.Update(p.frames_sent, p.frames_total,
               absl::StrFormat("stream %s: %d frames sent, %d with images", args.stream,
                               p.frames_sent, p.frames_with_images));
  };
  grpc::ClientContext context;
  connection.Prepare(context, /*unary=*/false);
  absl::StatusOr<v1::IngestReply> reply =
      client::IngestDataset(*connection.stub, context, *dataset, options, on_progress);
  bar.Finish();
  if (!reply.ok()) return connection.Annotate(reply.status());

  if (args.json) {
    const nlohmann::json out = {{"stream", reply->stream()},
                                {"frames_received", reply->frames_received()},
                                {"frames_durable", reply->frames_durable()},
                                {"frames_duplicate", reply->frames_duplicate()},
                                {"frames_kept", reply->frames_kept()},
                                {"sequences_closed", reply->sequences_closed()},
                                {"sequences_total", reply->sequences_total()}};
    std::cout << out.dump(2) << "\n";
    return absl::OkStatus();
  }
  std::printf("stream %s: %llu frames received (%llu already stored), %llu kept by the motion "
              "filter\n",
              reply->stream().c_str(), static_cast<unsigned long long>(reply->frames_received()),
              static_cast<unsigned long long>(reply->frames_duplicate()),
              static_cast<unsigned long long>(reply->frames_kept()));
  std::printf("  %llu frames of the stream stored; sequences: %llu closed by this ingest, %llu "
              "in the stream\n",
              static_cast<unsigned long long>(reply->frames_durable()),
              static_cast<unsigned long long>(reply->sequences_closed()),
              static_cast<unsigned long long>(reply->sequences_total()));
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// lrod submit

struct SubmitArgs {
  CoordinatorFlags coordinator;
  std::vector<std::string> streams;
  std::string constraints;
  std::string global_constraints;
  std::string config_file;
  uint32_t max_attempts = 0;
  bool follow = false;
  bool json = false;
};

absl::Status Submit(const SubmitArgs& args) {
  v1::SubmitJobRequest request;
  for (const std::string& s : args.streams) {
    if (!client::IsValidStreamName(s)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--streams: '", s, "' is not a stream name (1 to 64 characters of A-Z a-z 0-9 _ . -)"));
    }
    request.add_streams(s);
  }
  if (request.streams_size() == 0) return absl::InvalidArgumentError("--streams needs at least one stream");
  // Checked here, so a bad file gets an error naming it before anything is sent.
  LROD_ASSIGN_OR_RETURN(PipelineConfig config, LoadPipelineConfig(args.config_file));
  if (!args.config_file.empty()) request.set_config_json(config.json.dump());
  request.set_constraints(args.constraints);
  request.set_global_constraints(args.global_constraints);
  request.set_max_attempts(args.max_attempts);
  request.set_follow(args.follow);

  LROD_ASSIGN_OR_RETURN(CoordinatorConnection connection, args.coordinator.Connect());
  grpc::ClientContext context;
  connection.Prepare(context, /*unary=*/true);
  v1::SubmitJobReply reply;
  LROD_RETURN_IF_ERROR(connection.Check(connection.stub->SubmitJob(&context, request, &reply)));
  if (args.json) {
    std::cout << nlohmann::json{{"job_id", reply.job_id()}}.dump() << "\n";
  } else {
    std::printf("job %llu submitted over %s (follow it: lrod status --coordinator %s %llu --watch)\n",
                static_cast<unsigned long long>(reply.job_id()),
                absl::StrJoin(args.streams, ", ").c_str(), connection.address.c_str(),
                static_cast<unsigned long long>(reply.job_id()));
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------------
// lrod status / jobs / cancel

std::string FormatMs(int64_t ms) {
  if (ms <= 0) return "-";
  return absl::FormatTime("%Y-%m-%d %H:%M:%S", absl::FromUnixMillis(ms), absl::LocalTimeZone());
}

void PrintJob(const v1::JobStatus& s) {
  std::printf("job %llu: %s\n", static_cast<unsigned long long>(s.job_id()),
              client::JobStateName(s.state()).c_str());
  std::printf("  streams      %s\n", absl::StrJoin(s.streams(), ", ").c_str());
  if (!s.constraints().empty()) std::printf("  constraints  %s\n", s.constraints().c_str());
  if (!s.global_constraints().empty()) {
    std::printf("  global       %s\n", s.global_constraints().c_str());
  }
  if (s.awaiting_streams_size() > 0) {
    std::printf("  following    the ingest of %s (more tasks as it closes sequences)\n",
                absl::StrJoin(s.awaiting_streams(), ", ").c_str());
  }
  std::printf("  tasks        %llu total: %llu done, %llu leased, %llu queued, %llu failed\n",
              static_cast<unsigned long long>(s.tasks_total()),
              static_cast<unsigned long long>(s.tasks_done()),
              static_cast<unsigned long long>(s.tasks_leased()),
              static_cast<unsigned long long>(s.tasks_queued()),
              static_cast<unsigned long long>(s.tasks_failed()));
  std::printf("  frames %llu, candidates %llu, partial models %llu, objects %llu\n",
              static_cast<unsigned long long>(s.frames()),
              static_cast<unsigned long long>(s.candidates()),
              static_cast<unsigned long long>(s.partial_models()),
              static_cast<unsigned long long>(s.objects()));
  std::printf("  time         local %.1f s (summed over tasks), global %.1f s\n", s.local_seconds(),
              s.global_seconds());
  std::printf("  created      %s, finished %s\n", FormatMs(s.created_ms()).c_str(),
              FormatMs(s.finished_ms()).c_str());
  if (!s.error().empty()) std::printf("  error        %s\n", s.error().c_str());
}

void PrintJobOrJson(const v1::JobStatus& s, bool json) {
  if (json) {
    std::cout << client::JobStatusJson(s).dump(2) << "\n";
  } else {
    PrintJob(s);
  }
}

// A job that ended without its objects, as an error for the exit code: FAILED -> UNKNOWN (1),
// CANCELLED -> CANCELLED (6).
absl::Status JobOutcome(const v1::JobStatus& s) {
  if (s.state() == v1::JOB_STATE_FAILED) {
    return absl::UnknownError(absl::StrCat("job ", s.job_id(), " failed: ",
                                           s.error().empty() ? "no reason given" : s.error()));
  }
  if (s.state() == v1::JOB_STATE_CANCELLED) {
    return absl::CancelledError(absl::StrCat("job ", s.job_id(), " was cancelled",
                                             s.error().empty() ? "" : ": " + s.error()));
  }
  return absl::OkStatus();
}

struct StatusArgs {
  CoordinatorFlags coordinator;
  uint64_t job_id = 0;
  bool watch = false;
  bool json = false;
  double reconnect_s = 60.0;
};

// Follows WatchJob until the job finishes. A coordinator that restarts meanwhile is waited for
// (up to reconnect_s without any update) and watched again.
absl::StatusOr<v1::JobStatus> Watch(const CoordinatorConnection& connection, const StatusArgs& args) {
  v1::JobRequest request;
  request.set_job_id(args.job_id);
  ProgressLine bar;
  v1::JobStatus last;
  absl::Time give_up = absl::Now() + absl::Seconds(args.reconnect_s);
  for (;;) {
    grpc::ClientContext context;
    connection.Prepare(context, /*unary=*/false);
    std::unique_ptr<grpc::ClientReaderInterface<v1::JobStatus>> reader =
        connection.stub->WatchJob(&context, request);
    v1::JobStatus update;
    bool finished = false;
    while (reader->Read(&update)) {
      last = update;
      give_up = absl::Now() + absl::Seconds(args.reconnect_s);
      finished = client::JobFinished(update.state());
      bar.Update(update.tasks_done(), update.tasks_total(), client::JobProgressLine(update),
                 finished);
      if (finished) {
        context.TryCancel();  // the final status is all we need; do not wait for the close
        break;
      }
    }
    const grpc::Status status = reader->Finish();
    if (finished) break;
    const bool reconnectable = status.ok() || status.error_code() == grpc::StatusCode::UNAVAILABLE;
    if (!reconnectable) return connection.Check(status);
    const absl::Duration left = give_up - absl::Now();
    if (left <= absl::ZeroDuration() ||
        !client::WaitForCoordinator(connection, absl::ToDoubleSeconds(left))) {
      return absl::UnavailableError(absl::StrFormat(
          "lost the coordinator at %s while watching job %d (no answer for %g s)",
          connection.address, args.job_id, args.reconnect_s));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  bar.Finish();
  return last;
}

absl::Status Status(const StatusArgs& args) {
  LROD_ASSIGN_OR_RETURN(CoordinatorConnection connection, args.coordinator.Connect());
  if (!args.watch) {
    grpc::ClientContext context;
    connection.Prepare(context, /*unary=*/true);
    v1::JobRequest request;
    request.set_job_id(args.job_id);
    v1::JobStatus status;
    LROD_RETURN_IF_ERROR(connection.Check(connection.stub->GetJob(&context, request, &status)));
    PrintJobOrJson(status, args.json);
    return absl::OkStatus();
  }
  LROD_ASSIGN_OR_RETURN(v1::JobStatus final_status, Watch(connection, args));
  PrintJobOrJson(final_status, args.json);
  return JobOutcome(final_status);
}

struct JobsArgs {
  CoordinatorFlags coordinator;
  bool json = false;
};

absl::Status Jobs(const JobsArgs& args) {
  LROD_ASSIGN_OR_RETURN(CoordinatorConnection connection, args.coordinator.Connect());
  grpc::ClientContext context;
  connection.Prepare(context, /*unary=*/true);
  v1::ListJobsReply reply;
  LROD_RETURN_IF_ERROR(
      connection.Check(connection.stub->ListJobs(&context, v1::ListJobsRequest(), &reply)));
  if (args.json) {
    nlohmann::json out = {{"jobs", nlohmann::json::array()}};
    for (const auto& j : reply.jobs()) out["jobs"].push_back(client::JobStatusJson(j));
    std::cout << out.dump(2) << "\n";
    return absl::OkStatus();
  }
  std::printf("%5s  %-9s  %-11s  %7s  %-19s  %s\n", "JOB", "STATE", "TASKS DONE", "OBJECTS",
              "CREATED", "STREAMS");
  for (const auto& j : reply.jobs()) {
    std::printf("%5llu  %-9s  %11s  %7llu  %-19s  %s\n", static_cast<unsigned long long>(j.job_id()),
                client::JobStateName(j.state()).c_str(),
                absl::StrCat(j.tasks_done(), "/", j.tasks_total()).c_str(),
                static_cast<unsigned long long>(j.objects()), FormatMs(j.created_ms()).c_str(),
                absl::StrJoin(j.streams(), ",").c_str());
  }
  std::printf("%d jobs at %s\n", reply.jobs_size(), connection.address.c_str());
  return absl::OkStatus();
}

struct CancelArgs {
  CoordinatorFlags coordinator;
  uint64_t job_id = 0;
  bool json = false;
};

absl::Status Cancel(const CancelArgs& args) {
  LROD_ASSIGN_OR_RETURN(CoordinatorConnection connection, args.coordinator.Connect());
  grpc::ClientContext context;
  connection.Prepare(context, /*unary=*/true);
  v1::JobRequest request;
  request.set_job_id(args.job_id);
  v1::JobStatus status;
  LROD_RETURN_IF_ERROR(connection.Check(connection.stub->CancelJob(&context, request, &status)));
  PrintJobOrJson(status, args.json);
  return absl::OkStatus();
}

}  // namespace

void AddClusterCommands(CLI::App& app) {
  auto* ingest = new IngestArgs();
  CLI::App* in = app.add_subcommand(
      "ingest",
      "Stream a dataset into a running coordinator as the stream NAME. The coordinator applies "
      "the motion filter and cuts sequences (Θmotion, Θseq) and stores the kept frames; frames "
      "the motion filter drops are sent without their images (decided here from the poses, so "
      "they are never decoded). Idempotent: frames the coordinator already stores are no-ops, so "
      "an interrupted ingest is resumed by running the same command again. The motion options "
      "come from --config (its \"motion\" section) and must stay the same for a stream.\n"
      "DATASET is a folder (TUM RGB-D, Open3D, 7-Scenes/3DMatch, PCD; detected) or a URI such as "
      "sim:kitchen?minutes=2&seed=3.");
  ingest->coordinator.Add(in, /*required=*/true);
  in->add_option("--stream", ingest->stream, "Name of the stream, [A-Za-z0-9_.-]{1,64}")->required();
  in->add_option("DATASET", ingest->dataset, "Dataset folder or URI")->required();
  in->add_option("--poses", ingest->poses, "Which poses to use: auto, odometry, groundtruth, none");
  in->add_option("--config", ingest->config_file,
                 "JSON configuration file (as for lrod run); its \"dataset\" and \"motion\" "
                 "sections apply");
  in->add_option("--encode-threads", ingest->encode_threads,
                 "Threads encoding images (default 2)");
  in->add_option("--frame-encoding", ingest->frame_encoding,
                 "How images travel and are stored: raw (default: pixels as they are, cheapest "
                 "on CPU) or png (about a third fewer bytes on noisy frames, several times the "
                 "CPU); a coordinator reads both");
  in->add_flag("--send-all-images", ingest->send_all_images,
               "Send every frame's images, also those the motion filter will drop");
  in->add_flag("--json", ingest->json,
               "Print the coordinator's reply as JSON: stream, frames_received, frames_durable, "
               "frames_duplicate, frames_kept, sequences_closed, sequences_total");
  OnRun(in, [ingest] { return Ingest(*ingest); });

  auto* submit = new SubmitArgs();
  CLI::App* sub = app.add_subcommand(
      "submit",
      "Submit a discovery job over ingested streams: one task per sequence, leased to the "
      "workers, then the global object step. Prints the job id (follow it with lrod status "
      "--watch).");
  submit->coordinator.Add(sub, /*required=*/true);
  sub->add_option("--streams", submit->streams, "Streams to process, comma separated: A,B")
      ->required()
      ->delimiter(',');
  sub->add_option("--constraints", submit->constraints,
                  std::string("Local constraint expression (default: ") + discovery::kDefaultLocalExpression +
                      "; see lrod constraints list)");
  sub->add_option("--global-constraints", submit->global_constraints,
                  std::string("Global constraint expression (default: ") + discovery::kDefaultGlobalExpression + ")");
  sub->add_option("--config", submit->config_file,
                  "JSON pipeline configuration file (as for lrod run), checked here and sent");
  sub->add_option("--max-attempts", submit->max_attempts,
                  "Attempts per task before the job fails (default: the coordinator's, 3)");
  sub->add_flag("--follow", submit->follow,
                "Also take the sequences that the streams' ingest closes from now on, each as soon "
                "as it is closed, until an ingest of every stream has finished (the streams need "
                "not exist yet); then the global step. Needs a sequenced expression (with seq)");
  sub->add_flag("--json", submit->json, "Print {\"job_id\": N}");
  OnRun(sub, [submit] { return Submit(*submit); });

  auto* status = new StatusArgs();
  CLI::App* st = app.add_subcommand(
      "status",
      "Show a job: state (QUEUED RUNNING SUCCEEDED FAILED CANCELLED), tasks, counts, time. With "
      "--watch, follow it until it finishes (a progress line on a terminal), print the final "
      "status, and exit 1 if it FAILED, 6 if it was CANCELLED.");
  status->coordinator.Add(st, /*required=*/true);
  st->add_option("JOB", status->job_id, "Job id (from lrod submit or lrod jobs)")->required();
  st->add_flag("--watch", status->watch, "Follow the job until it finishes");
  st->add_option("--reconnect", status->reconnect_s,
                 "With --watch: seconds to wait for a coordinator that went away (default 60)");
  st->add_flag("--json", status->json,
               "JSON: job_id, state, streams, tasks_total/queued/leased/done/failed, "
               "partial_models, objects, frames, candidates, evaluations, seconds, error");
  OnRun(st, [status] { return Status(*status); });

  auto* jobs = new JobsArgs();
  CLI::App* jb = app.add_subcommand("jobs", "List the coordinator's jobs, oldest first");
  jobs->coordinator.Add(jb, /*required=*/true);
  jb->add_flag("--json", jobs->json, "JSON: {\"jobs\": [status, ...]} as lrod status --json");
  OnRun(jb, [jobs] { return Jobs(*jobs); });

  auto* cancel = new CancelArgs();
  CLI::App* cn = app.add_subcommand(
      "cancel", "Cancel a job: its queued tasks are dropped and leased ones are abandoned");
  cancel->coordinator.Add(cn, /*required=*/true);
  cn->add_option("JOB", cancel->job_id, "Job id")->required();
  cn->add_flag("--json", cancel->json, "Print the job's status after cancelling as JSON");
  OnRun(cn, [cancel] { return Cancel(*cancel); });
}

}  // namespace lrod::cli
