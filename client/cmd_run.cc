// `lrod run DATASET`: discovery end to end in this process, results into --data-dir.

#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <fstream>
#include <iostream>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "absl/cleanup/cleanup.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/cli.h"
#include "common/progress.h"
#include "common/status_macros.h"
#include "dataset/open_dataset.h"
#include "client/ingest_client.h"
#include "common/clock.h"
#include "coordinator/coordinator.h"
#include "coordinator/records.h"
#include "coordinator/service.h"
#include "coordinator/store_layout.h"
#include "discovery/global_step.h"
#include "discovery/local_step.h"
#include "discovery/registry.h"
#include "pipeline/pipeline.h"
#include "proto/convert.h"
#include "proto/grpc_util.h"
#include "results/results.h"
#include "worker/worker.h"

namespace lrod::cli {
namespace {

struct RunArgs {
  std::string dataset;
  std::string data_dir = "lrod-data";
  std::string export_dir;
  std::string constraints;
  std::string global_constraints;
  std::string config_file;
  std::string poses;
  std::string stream;
  int threads = -1;
  bool json = false;
  bool print_config = false;
  bool verbose = false;
};

absl::StatusOr<pipeline::PipelineOptions> LoadOptions(const RunArgs& args) {
  nlohmann::json config = nlohmann::json::object();
  if (!args.config_file.empty()) {
    std::ifstream in(args.config_file);
    if (!in) return absl::NotFoundError(absl::StrCat("cannot open config file ", args.config_file));
    try {
      config = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      return absl::InvalidArgumentError(absl::StrCat(args.config_file, ": ", e.what()));
    }
  }
  auto options = pipeline::OptionsFromJson(config);
  if (!options.ok()) {
    if (args.config_file.empty()) return options.status();
    return absl::InvalidArgumentError(absl::StrCat(args.config_file, ": ", options.status().message()));
  }
  if (!args.constraints.empty()) options->local.expression = args.constraints;
  if (!args.global_constraints.empty()) options->global.expression = args.global_constraints;
  if (args.threads >= 0) {
    options->threads = args.threads;
    options->global.threads = args.threads;  // the global step's CSG and object models
  }
  if (!args.poses.empty()) options->dataset.poses = args.poses;
  LROD_RETURN_IF_ERROR(options->Validate());
  // Expressions are checked before anything is read or stored.
  const auto& registry = discovery::ConstraintRegistry::Builtin();
  if (auto local = discovery::BoundExpression::Parse(options->local.expression, registry,
                                                     options->local.constraint_options);
      !local.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--constraints: ", local.status().message()));
  }
  if (auto global = discovery::BoundExpression::Parse(options->global.expression, registry,
                                                      options->global.constraint_options);
      !global.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--global-constraints: ", global.status().message()));
  }
  return options;
}

// A stream name from the dataset's path or URI: [A-Za-z0-9_.-], at most 64 characters.
std::string StreamNameFor(const std::string& dataset) {
  std::string name;
  for (char ch : dataset) {
    const bool ok = std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '.' || ch == '-';
    name.push_back(ok ? ch : '_');
  }
  while (!name.empty() && (name.front() == '_' || name.front() == '.')) name.erase(name.begin());
  if (name.size() > 64) name = name.substr(name.size() - 64);
  return name.empty() ? "stream" : name;
}

void PrintSummary(const nlohmann::json& j, const results::RunResults& r, const std::string& data_dir) {
  const auto& sec = j["seconds"];
  std::printf("%s (stream %s, job %llu)\n", j["dataset"].get<std::string>().c_str(),
              j["stream"].get<std::string>().c_str(), j["job_id"].get<unsigned long long>());
  std::printf("  frames read %llu, kept %llu, sequences %llu\n", j["frames_read"].get<unsigned long long>(),
              j["frames_kept"].get<unsigned long long>(), j["sequences"].get<unsigned long long>());
  std::printf("  candidates %llu, partial models %llu, objects %llu\n", j["candidates"].get<unsigned long long>(),
              j["partial_models"].get<unsigned long long>(), j["objects"].get<unsigned long long>());
  std::printf("  time %.1f s (ingest %.1f s; candidates %.1f s, local %.1f s of which CSGs %.1f s, summed over "
              "threads; global %.1f s), %.0f frames/s\n",
              sec["total"].get<double>(), sec["ingest"].get<double>(), sec["candidates"].get<double>(),
              sec["local"].get<double>(), sec["local_csg"].get<double>(), sec["global"].get<double>(),
              sec["total"].get<double>() > 0 ? j["frames_read"].get<double>() / sec["total"].get<double>() : 0.0);
  if (!r.objects.empty()) {
    std::printf("\n  %4s  %-24s  %-20s  %5s  %s\n", "ID", "CENTROID (m)", "SIZE (m)", "CANDS", "SEEN (s)");
    for (const auto& o : r.objects) {
      std::printf("  %4llu  %7.3f %7.3f %7.3f  %6.3f %6.3f %6.3f  %5zu  %.1f-%.1f\n",
                  static_cast<unsigned long long>(o.id), o.centroid.x(), o.centroid.y(), o.centroid.z(),
                  o.size.x(), o.size.y(), o.size.z(), o.candidate_ids.size(), o.first_seen, o.last_seen);
    }
  }
  std::printf("\nstored in %s (lrod objects list --data-dir %s)\n", data_dir.c_str(), data_dir.c_str());
}

// A configuration as it decides results: without the thread counts, which never change them.
nlohmann::json WithoutThreads(nlohmann::json config) {
  if (config.is_object()) {
    config.erase("threads");
    if (config.contains("global") && config["global"].is_object()) config["global"].erase("threads");
  }
  return config;
}

// The newest unfinished job of the store over `stream` alone with this configuration (thread
// counts aside) that an interrupted run left: with `following`, one that still follows the
// stream's ingest; without, one whose ingest had ended (killed during its local or global step).
absl::StatusOr<std::optional<uint64_t>> JobToResume(const storage::Store& store, const std::string& stream,
                                                    const nlohmann::json& config, bool following) {
  const nlohmann::json wanted = WithoutThreads(config);
  std::optional<uint64_t> found;
  absl::Status parse_error;
  LROD_RETURN_IF_ERROR(store.Scan(storage::Table::kJobs, "", "", [&](std::string_view key, std::string_view value) {
    absl::StatusOr<v1::JobRecord> job = coordinator::ParseRecord<v1::JobRecord>(value, "jobs", key);
    if (!job.ok()) {
      parse_error = job.status();
      return false;
    }
    const bool unfinished = job->state() == v1::JOB_STATE_QUEUED || job->state() == v1::JOB_STATE_RUNNING;
    const bool over_stream = job->streams_size() == 1 && job->streams(0) == stream;
    const bool follows = job->awaiting_streams_size() == 1 && job->awaiting_streams(0) == stream;
    const bool ended = job->awaiting_streams_size() == 0;
    if (unfinished && over_stream && (following ? follows : ended) &&
        WithoutThreads(nlohmann::json::parse(job->config_json(), nullptr, false)) == wanted) {
      found = job->job_id();  // keys ascend with the id: the newest wins
    }
    return true;
  }));
  LROD_RETURN_IF_ERROR(parse_error);
  return found;
}

nlohmann::json EvaluationsJson(const discovery::ConstraintCounters& counters) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [name, n] : counters.EvaluationsByName()) out[name] = n;
  return out;
}

absl::Status Run(const RunArgs& args) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  LROD_ASSIGN_OR_RETURN(pipeline::PipelineOptions options, LoadOptions(args));
  if (args.print_config) {
    std::cout << nlohmann::json(options).dump(2) << "\n";
    return absl::OkStatus();
  }
  if (args.dataset.empty()) return absl::InvalidArgumentError("DATASET is required (a path or a sim: URI)");
  LROD_ASSIGN_OR_RETURN(std::unique_ptr<Dataset> dataset, OpenDataset(args.dataset, options.dataset));
  // The in-process coordinator and worker log what they do only when asked.
  spdlog::set_level(args.verbose ? spdlog::level::info : spdlog::level::warn);
  const int threads = options.threads > 0 ? options.threads
                                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

  // The service, in this process: the coordinator over the store in --data-dir, its gRPC
  // service on an in-process channel, and one worker with a slot per thread.
  LROD_ASSIGN_OR_RETURN(std::unique_ptr<storage::Store> store, coordinator::OpenDataDir(args.data_dir));
  LROD_ASSIGN_OR_RETURN(std::unique_ptr<coordinator::Coordinator> service,
                        coordinator::Coordinator::Open(store.get(), &SystemClock::Get(), {}));
  LROD_ASSIGN_OR_RETURN(coordinator::RunningServer server, coordinator::StartServer(service.get(), ""));
  std::shared_ptr<grpc::Channel> channel = server.InProcessChannel();
  std::unique_ptr<v1::Coordinator::Stub> stub = v1::Coordinator::NewStub(channel);
  worker::WorkerOptions worker_options;
  worker_options.threads = threads;
  worker_options.name = "lrod run";
  worker::Worker worker(channel, worker_options);
  absl::Status worker_status;
  std::thread worker_thread([&] { worker_status = worker.Run(); });
  absl::Cleanup stop = [&] {
    worker.Stop(/*finish_current=*/false);
    worker_thread.join();
    server.Shutdown(1000);
  };

  ProgressLine bar;
  const std::string stream = args.stream.empty() ? StreamNameFor(args.dataset) : args.stream;
  v1::SubmitJobRequest submit;
  submit.add_streams(stream);
  submit.set_config_json(nlohmann::json(options).dump());
  // A sequenced expression gets its job before the ingest, following it: each sequence is
  // worked on as soon as it is closed, while the next ones are read (the paper ran candidate
  // generation alongside data acquisition). `visual` compares the whole stream: after it.
  LROD_ASSIGN_OR_RETURN(discovery::BoundExpression local_theta,
                        discovery::BoundExpression::Parse(options.local.expression,
                                                          discovery::ConstraintRegistry::Builtin(),
                                                          options.local.constraint_options));
  const bool sequenced = pipeline::ExpressionUsesSeq(local_theta);
  submit.set_follow(sequenced);
  v1::SubmitJobReply submitted;
  auto submit_job = [&]() -> absl::Status {
    grpc::ClientContext context;
    return wire::FromGrpc(stub->SubmitJob(&context, submit, &submitted));
  };
  // A run that was interrupted (Ctrl-C, a crash) during its ingest left its job following this
  // stream: this run's ingest resumes the stream and that job carries on. One interrupted after
  // its ingest left a job that needs no more frames: when this run's ingest stores none, that job
  // is the one to finish. Either way the store gets one set of objects.
  LROD_ASSIGN_OR_RETURN(std::optional<uint64_t> resumed,
                        JobToResume(*store, stream, nlohmann::json(options), /*following=*/true));
  std::optional<uint64_t> resumable_ended;
  if (!resumed.has_value()) {
    LROD_ASSIGN_OR_RETURN(resumable_ended, JobToResume(*store, stream, nlohmann::json(options), /*following=*/false));
  }
  if (resumed.has_value()) {
    submitted.set_job_id(*resumed);
    spdlog::warn("resuming job {}, which an interrupted run left following stream {}", *resumed, stream);
  } else if (sequenced && !resumable_ended.has_value()) {
    LROD_RETURN_IF_ERROR(submit_job());
  }
  const bool job_follows_ingest = resumed.has_value() || (sequenced && !resumable_ended.has_value());
  auto job_status = [&]() -> std::optional<v1::JobStatus> {
    grpc::ClientContext context;
    v1::JobRequest request;
    request.set_job_id(submitted.job_id());
    v1::JobStatus s;
    if (!stub->GetJob(&context, request, &s).ok()) return std::nullopt;
    return s;
  };

  client::IngestClientOptions ingest;
  ingest.stream = stream;
  ingest.motion = options.motion;
  ingest.encode_threads = threads;
  absl::StatusOr<v1::IngestReply> ingest_reply =
      client::IngestDataset(*stub, *dataset, ingest, [&](const client::IngestProgress& p) {
        if (p.frames_read % 16 != 0) return;
        std::string job;
        if (sequenced && bar.enabled()) {
          if (std::optional<v1::JobStatus> s = job_status()) {
            job = absl::StrFormat("; job %d: %d of %d sequences done", s->job_id(), s->tasks_done(), s->tasks_total());
          }
        }
        bar.Update(p.frames_read, p.frames_total,
                   absl::StrFormat("ingest: %d frames, %d with images%s", p.frames_read, p.frames_with_images, job));
      });
  if (!ingest_reply.ok()) {
    if (job_follows_ingest) {
      // The job still awaits the stream; the next run of it would be taken for its rest.
      grpc::ClientContext context;
      v1::JobRequest request;
      request.set_job_id(submitted.job_id());
      v1::JobStatus ignored;
      (void)stub->CancelJob(&context, request, &ignored);
    }
    return ingest_reply.status();
  }
  const v1::IngestReply& ingested = *ingest_reply;
  const double ingest_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  // The interrupted run's job is the one to finish when its tasks cover every sequence of the
  // stream (this ingest added none, and none was closed since that job was submitted).
  std::optional<v1::JobStatus> ended_job;
  if (resumable_ended.has_value()) {
    grpc::ClientContext context;
    v1::JobRequest request;
    request.set_job_id(*resumable_ended);
    v1::JobStatus s;
    LROD_RETURN_IF_ERROR(wire::FromGrpc(stub->GetJob(&context, request, &s)));
    ended_job = s;
  }
  if (ended_job.has_value() && ended_job->sequences() == ingested.sequences_total()) {
    submitted.set_job_id(*resumable_ended);
    spdlog::warn("resuming job {}, which an interrupted run left unfinished after its ingest of stream {}",
                 *resumable_ended, stream);
  } else if (!job_follows_ingest) {
    if (resumable_ended.has_value()) {
      spdlog::warn("job {}, which an interrupted run left unfinished, lacks sequences the stream has now; "
                   "it completes beside this run's job", *resumable_ended);
    }
    submit.set_follow(false);  // the ingest is over: a following job would wait for the next one
    LROD_RETURN_IF_ERROR(submit_job());
  }

  v1::JobStatus status;
  {
    grpc::ClientContext context;
    v1::JobRequest request;
    request.set_job_id(submitted.job_id());
    std::unique_ptr<grpc::ClientReader<v1::JobStatus>> watch = stub->WatchJob(&context, request);
    while (watch->Read(&status)) {
      bar.Update(status.tasks_done(), status.tasks_total(),
                 absl::StrFormat("job %d: %d of %d sequences, %d partial models%s", status.job_id(),
                                 status.tasks_done(), status.tasks_total(), status.partial_models(),
                                 status.tasks_done() == status.tasks_total() ? ", global step" : ""),
                 false);
    }
    LROD_RETURN_IF_ERROR(wire::FromGrpc(watch->Finish()));
  }
  bar.Finish();
  std::move(stop).Invoke();
  if (status.state() != v1::JOB_STATE_SUCCEEDED) {
    return absl::AbortedError(absl::StrCat("job ", status.job_id(), " ", v1::JobState_Name(status.state()),
                                           ": ", status.error()));
  }
  // The summary needs the objects alone; the points and the members' masks only for --export.
  const bool exporting = !args.export_dir.empty();
  LROD_ASSIGN_OR_RETURN(results::RunResults stored,
                        coordinator::LoadRunResults(*store, submitted.job_id(), exporting, exporting));
  stored.run.dataset = args.dataset;
  stored.run.producer = "lrod " LROD_VERSION;
  if (!args.export_dir.empty()) LROD_RETURN_IF_ERROR(results::WriteResults(stored, args.export_dir));
  LROD_ASSIGN_OR_RETURN(std::optional<v1::JobRecord> job,
                        coordinator::ReadRecord<v1::JobRecord>(*store, storage::Table::kJobs,
                                                               coordinator::keys::Job(submitted.job_id())));
  const discovery::ConstraintCounters local = wire::FromProto(job->local_counters());
  const discovery::ConstraintCounters global = wire::FromProto(job->global_counters());
  const double total = std::chrono::duration<double>(Clock::now() - start).count();
  nlohmann::json out = {
      {"dataset", args.dataset},
      {"stream", stream},
      {"job_id", submitted.job_id()},
      {"data_dir", args.data_dir},
      {"frames_read", ingested.frames_received()},
      {"frames_kept", status.frames()},
      {"sequences", status.sequences()},
      {"candidates", status.candidates()},
      {"partial_models", status.partial_models()},
      {"objects", status.objects()},
      {"evaluations", EvaluationsJson(local)},
      {"global_evaluations", EvaluationsJson(global)},
      {"counters", {{"local", local.ToJson()}, {"global", global.ToJson()}}},
      {"seconds", {{"total", total},
                   {"ingest", ingest_seconds},
                   {"candidates", status.candidate_seconds()},
                   {"local", status.local_seconds()},
                   {"local_csg", status.local_csg_seconds()},
                   {"global", status.global_seconds()}}}};
  if (args.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    PrintSummary(out, stored, args.data_dir);
  }
  return absl::OkStatus();
}

}  // namespace

void AddRunCommand(CLI::App& app) {
  auto* args = new RunArgs();
  CLI::App* run = app.add_subcommand(
      "run",
      "Discover objects in an RGB-D stream on this machine: the coordinator and workers of the lrod "
      "service run inside this process over the store in --data-dir. The stream is ingested (motion "
      "filter, sequences) while a job follows it: each sequence, once closed, gets its candidates, local "
      "CSG and partial models (sequences in parallel); after the last one, the global object CSG and "
      "the 3D models. Objects persist in the store and accumulate over runs.\n"
      "DATASET is a folder (TUM RGB-D, Open3D, 7-Scenes/3DMatch, PCD; detected) or a URI such as "
      "sim:kitchen?minutes=2&seed=3. `lrod eval`, `lrod objects ... --data-dir` read the store; "
      "--export writes the catalog and one PLY per object to a folder.");
  run->add_option("DATASET", args->dataset, "Dataset folder or URI");
  run->add_option("--data-dir", args->data_dir, "The store (created when missing; default ./lrod-data)");
  run->add_option("--export", args->export_dir, "Also write the catalog and PLYs here");
  run->add_option("--constraints", args->constraints,
                  std::string("Local constraint expression (default: ") + discovery::kDefaultLocalExpression +
                      "; `visual` = the paper's visual-only baseline)");
  run->add_option("--global-constraints", args->global_constraints,
                  std::string("Global constraint expression (default: ") + discovery::kDefaultGlobalExpression + ")");
  run->add_option("--config", args->config_file,
                  "JSON configuration file; any subset of what --print-config shows");
  run->add_option("--threads", args->threads,
                  "Threads for the sequences and for the global step (default: one per core); the "
                  "objects are the same for any count");
  run->add_option("--stream", args->stream,
                  "Name of the stream in the store (default: from DATASET). Running the same stream "
                  "again re-uses its stored frames and adds a new job");
  run->add_option("--poses", args->poses, "Which poses to use: auto, odometry, groundtruth, none");
  run->add_flag("--json", args->json,
                "Print one JSON object instead of the summary: frames_read, frames_kept, sequences, "
                "candidates, partial_models, objects, evaluations (per constraint), counters, and "
                "seconds (total, ingest, candidates, local and the part of it building CSGs "
                "local_csg, both summed over threads, global)");
  run->add_flag("--verbose", args->verbose, "Log the coordinator's and the worker's events (stderr)");
  run->add_flag("--print-config", args->print_config,
                "Print the effective configuration (defaults, --config, flags) and exit");
  OnRun(run, [args] { return Run(*args); });
}

}  // namespace lrod::cli
