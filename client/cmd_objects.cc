// `lrod objects list|show|export`: the stored objects, from a local results folder
// (--data-dir DIR) or a running coordinator (--coordinator ADDR). Filters and JSON are the same
// for both (client/object_query.h, proto/object_filter.h).

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "client/cli.h"
#include "client/cmd_common.h"
#include "client/object_query.h"
#include "client/render_model.h"
#include "common/status_macros.h"
#include "coordinator/store_layout.h"
#include "results/file_util.h"
#include "proto/object_filter.h"
#include "results/ply.h"
#include "results/results.h"

namespace lrod::cli {
namespace {

using client::CoordinatorConnection;

struct ObjectsArgs {
  CoordinatorFlags coordinator;
  std::string data_dir;
  bool json = false;
  uint64_t id = 0;
  std::string out;
  // list filters, as typed
  std::string stream;
  uint64_t job_id = 0;
  double seen_after = 0, seen_before = 0, min_size = 0, max_size = 0;
  CLI::Option *seen_after_opt = nullptr, *seen_before_opt = nullptr, *min_size_opt = nullptr,
              *max_size_opt = nullptr, *tolerance_opt = nullptr;
  std::string color;
  double color_tolerance = 0;
  std::string box;
  int view_pixels = 320;
};

absl::Status CheckSource(const ObjectsArgs& args) {
  if (args.data_dir.empty() == args.coordinator.address.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        args.data_dir.empty() ? "no source given" : "both --data-dir and --coordinator given",
        ": name exactly one of --data-dir DIR (a store or a results folder) and "
        "--coordinator ADDR (a running lrod-coordinator)"));
  }
  return absl::OkStatus();
}

// ObjectFilter messages speak of fields; a user typed flags.
absl::Status InFlagTerms(const absl::Status& status) {
  return absl::Status(
      status.code(),
      absl::StrReplaceAll(status.message(), {{"filter.seen_after", "--seen-after"},
                                             {"filter.seen_before", "--seen-before"},
                                             {"filter.min_size", "--min-size"},
                                             {"filter.max_size", "--max-size"},
                                             {"filter.color_tolerance", "--color-tolerance"},
                                             {"filter.color", "--color"},
                                             {"filter.box_min", "--box"},
                                             {"filter.box_max", "--box"},
                                             {"filter.stream", "--stream"},
                                             {"filter.job_id", "--job"}}));
}

absl::StatusOr<v1::ObjectFilter> FilterFromFlags(const ObjectsArgs& args) {
  v1::ObjectFilter f;
  f.set_stream(args.stream);
  f.set_job_id(args.job_id);
  if (args.seen_after_opt->count() > 0) f.set_seen_after(args.seen_after);
  if (args.seen_before_opt->count() > 0) f.set_seen_before(args.seen_before);
  if (args.min_size_opt->count() > 0) f.set_min_size(args.min_size);
  if (args.max_size_opt->count() > 0) f.set_max_size(args.max_size);
  if (!args.color.empty()) {
    LROD_ASSIGN_OR_RETURN(auto rgb, client::ParseColor(args.color, "--color"));
    for (uint32_t c : rgb) f.add_color(c);
  }
  if (args.tolerance_opt->count() > 0) {
    if (args.color.empty()) {
      return absl::InvalidArgumentError("--color-tolerance needs --color");
    }
    if (!(args.color_tolerance > 0)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--color-tolerance must be > 0, got ", args.color_tolerance));
    }
    f.set_color_tolerance(args.color_tolerance);
  }
  if (!args.box.empty()) {
    LROD_ASSIGN_OR_RETURN(auto box, client::ParseBox(args.box, "--box"));
    for (int i = 0; i < 3; ++i) f.add_box_min(box[i]);
    for (int i = 0; i < 3; ++i) f.add_box_max(box[i + 3]);
  }
  if (auto s = wire::ValidateObjectFilter(f); !s.ok()) return InFlagTerms(s);
  return f;
}

void PrintTable(const std::vector<v1::ObjectSummary>& objects) {
  std::printf("%4s  %-24s  %-20s  %5s  %-15s  %-11s  %s\n", "ID", "CENTROID (m)", "SIZE (m)",
              "CANDS", "SEEN (s)", "COLOR", "JOB");
  for (const auto& o : objects) {
    const auto at = [](const auto& v, int i) { return i < v.size() ? v[i] : 0.0; };
    const std::string color =
        o.color_size() == 3 ? absl::StrJoin(o.color(), ",") : std::string("-");
    const std::string job = o.job_id() != 0 ? absl::StrCat(o.job_id()) : std::string("-");
    std::printf("%4llu  %7.3f %7.3f %7.3f  %6.3f %6.3f %6.3f  %5llu  %7.2f-%-7.2f  %-11s  %s\n",
                static_cast<unsigned long long>(o.object_id()), at(o.centroid(), 0),
                at(o.centroid(), 1), at(o.centroid(), 2), at(o.size(), 0), at(o.size(), 1),
                at(o.size(), 2), static_cast<unsigned long long>(o.candidates()), o.first_seen(),
                o.last_seen(), color.c_str(), job.c_str());
  }
}

// --- a results folder ------------------------------------------------------------------------

std::string PlyName(const results::ObjectRecord& o) {
  return o.ply_file.empty() ? results::DefaultPlyName(o.id) : o.ply_file;
}

absl::Status ListLocal(const ObjectsArgs& args, const v1::ObjectFilter& filter) {
  if (!filter.stream().empty() || filter.job_id() != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--stream and --job select by what a coordinator records; the results folder ",
        args.data_dir, " has no streams or jobs (use --coordinator)"));
  }
  // The clouds give each object's mean colour (shown, and what --color compares).
  LROD_ASSIGN_OR_RETURN(results::RunResults r, results::ReadResults(args.data_dir));
  std::vector<v1::ObjectSummary> matching;
  std::vector<std::string> ply;
  for (const auto& o : r.objects) {
    v1::ObjectSummary s = client::ToObjectSummary(o);
    if (!wire::ObjectMatches(s, filter)) continue;
    matching.push_back(std::move(s));
    ply.push_back(PlyName(o));
  }
  if (args.json) {
    nlohmann::json out = {{"data_dir", args.data_dir}, {"objects", nlohmann::json::array()}};
    for (size_t i = 0; i < matching.size(); ++i) {
      nlohmann::json j = client::ObjectSummaryJson(matching[i]);
      j["ply"] = ply[i];
      out["objects"].push_back(std::move(j));
    }
    std::cout << out.dump(2) << "\n";
    return absl::OkStatus();
  }
  PrintTable(matching);
  std::printf("%zu of %zu objects in %s\n", matching.size(), r.objects.size(), args.data_dir.c_str());
  return absl::OkStatus();
}

absl::StatusOr<results::ObjectRecord> FindLocal(const results::RunResults& r, uint64_t id,
                                                const std::string& dir) {
  for (const auto& o : r.objects) {
    if (o.id == id) return o;
  }
  return absl::NotFoundError(absl::StrCat("no object ", id, " in ", dir));
}

absl::Status ShowLocal(const ObjectsArgs& args) {
  LROD_ASSIGN_OR_RETURN(results::RunResults r, results::ReadResults(args.data_dir));
  LROD_ASSIGN_OR_RETURN(results::ObjectRecord o, FindLocal(r, args.id, args.data_dir));
  const v1::ObjectSummary s = client::ToObjectSummary(o);
  nlohmann::json j = client::ObjectSummaryJson(s);
  j["ply"] = PlyName(o);
  j["points"] = s.points();
  j["candidate_ids"] = o.candidate_ids;
  std::cout << j.dump(2) << "\n";
  return absl::OkStatus();
}

absl::Status ExportLocal(const ObjectsArgs& args) {
  LROD_ASSIGN_OR_RETURN(results::RunResults r, results::ReadResults(args.data_dir));
  LROD_ASSIGN_OR_RETURN(results::ObjectRecord o, FindLocal(r, args.id, args.data_dir));
  LROD_RETURN_IF_ERROR(results::WritePly(o.cloud, args.out));  // temporary file + rename
  if (args.json) {
    std::cout << nlohmann::json{{"id", args.id}, {"out", args.out}, {"points", o.cloud.points.size()}}.dump()
              << "\n";
    return absl::OkStatus();
  }
  std::printf("wrote %zu points of object %llu to %s\n", o.cloud.points.size(),
              static_cast<unsigned long long>(args.id), args.out.c_str());
  return absl::OkStatus();
}

// --- a store (lrod run's or a stopped coordinator's data directory) ---------------------------

nlohmann::json DetailJson(const v1::ObjectDetail& detail) {
  nlohmann::json j = client::ObjectSummaryJson(detail.summary());
  j["points"] = detail.summary().points();
  j["candidate_ids"] =
      std::vector<uint64_t>(detail.candidate_ids().begin(), detail.candidate_ids().end());
  j["sightings"] = nlohmann::json::array();
  for (const auto& s : detail.sightings()) {
    j["sightings"].push_back({{"stream", s.stream()},
                              {"sequence_id", s.sequence_id()},
                              {"first_seen", s.first_seen()},
                              {"last_seen", s.last_seen()},
                              {"candidates", s.candidates()}});
  }
  return j;
}

void PrintObjects(const std::vector<v1::ObjectSummary>& objects, bool json, const char* source_key,
                  const std::string& source) {
  if (json) {
    nlohmann::json out = {{source_key, source}, {"objects", nlohmann::json::array()}};
    for (const auto& o : objects) {
      nlohmann::json j = client::ObjectSummaryJson(o);
      j["ply"] = results::DefaultPlyName(o.object_id());  // its name in an --export folder
      out["objects"].push_back(std::move(j));
    }
    std::cout << out.dump(2) << "\n";
    return;
  }
  PrintTable(objects);
  std::printf("%zu objects in %s\n", objects.size(), source.c_str());
}

absl::Status ListStore(const ObjectsArgs& args, const v1::ObjectFilter& filter) {
  LROD_ASSIGN_OR_RETURN(auto store, coordinator::OpenDataDir(args.data_dir, /*read_only=*/true));
  LROD_ASSIGN_OR_RETURN(std::vector<v1::ObjectSummary> objects, coordinator::ListStoredObjects(*store, filter));
  PrintObjects(objects, args.json, "data_dir", args.data_dir);
  return absl::OkStatus();
}

absl::Status ShowStore(const ObjectsArgs& args) {
  LROD_ASSIGN_OR_RETURN(auto store, coordinator::OpenDataDir(args.data_dir, /*read_only=*/true));
  absl::StatusOr<v1::ObjectDetail> detail = coordinator::GetStoredObject(*store, args.id);
  if (!detail.ok()) return absl::Status(detail.status().code(), absl::StrCat(detail.status().message(), " in ", args.data_dir));
  std::cout << DetailJson(*detail).dump(2) << "\n";
  return absl::OkStatus();
}

absl::Status ExportStore(const ObjectsArgs& args) {
  LROD_ASSIGN_OR_RETURN(auto store, coordinator::OpenDataDir(args.data_dir, /*read_only=*/true));
  absl::StatusOr<std::string> ply = coordinator::StoredObjectPly(*store, args.id);
  if (!ply.ok()) return absl::Status(ply.status().code(), absl::StrCat(ply.status().message(), " in ", args.data_dir));
  LROD_RETURN_IF_ERROR(results::WriteFileAtomically(args.out, *ply));
  if (args.json) {
    std::cout << nlohmann::json{{"id", args.id}, {"out", args.out}, {"bytes", ply->size()}}.dump() << "\n";
    return absl::OkStatus();
  }
  std::printf("wrote object %llu (%s) to %s\n", static_cast<unsigned long long>(args.id),
              HumanBytes(ply->size()).c_str(), args.out.c_str());
  return absl::OkStatus();
}

// --- a coordinator ---------------------------------------------------------------------------

absl::Status ListRemote(const ObjectsArgs& args, const v1::ObjectFilter& filter) {
  LROD_ASSIGN_OR_RETURN(CoordinatorConnection connection, args.coordinator.Connect());
  grpc::ClientContext context;
  connection.Prepare(context, /*unary=*/true);
  v1::ListObjectsRequest request;
  *request.mutable_filter() = filter;
  v1::ListObjectsReply reply;
  LROD_RETURN_IF_ERROR(connection.Check(connection.stub->ListObjects(&context, request, &reply)));
  PrintObjects({reply.objects().begin(), reply.objects().end()}, args.json, "coordinator", connection.address);
  return absl::OkStatus();
}

absl::Status ShowRemote(const ObjectsArgs& args) {
  LROD_ASSIGN_OR_RETURN(CoordinatorConnection connection, args.coordinator.Connect());
  grpc::ClientContext context;
  connection.Prepare(context, /*unary=*/true);
  v1::ObjectRequest request;
  request.set_object_id(args.id);
  v1::ObjectDetail detail;
  LROD_RETURN_IF_ERROR(connection.Check(connection.stub->GetObject(&context, request, &detail)));
  std::cout << DetailJson(detail).dump(2) << "\n";
  return absl::OkStatus();
}

// Writes the PLY chunks as they arrive into `path`.lrod-tmp, then fsync and rename: the output
// file is the whole model or untouched.
absl::Status ExportRemote(const ObjectsArgs& args) {
  LROD_ASSIGN_OR_RETURN(CoordinatorConnection connection, args.coordinator.Connect());
  const std::string temporary = args.out + ".lrod-tmp";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    return absl::PermissionDeniedError(
        absl::StrCat("cannot write ", temporary, ": ", std::strerror(errno)));
  }
  auto fail = [&](absl::Status s) {
    ::close(fd);
    std::filesystem::remove(temporary);
    return s;
  };
  grpc::ClientContext context;
  connection.Prepare(context, /*unary=*/false);
  v1::ObjectRequest request;
  request.set_object_id(args.id);
  std::unique_ptr<grpc::ClientReaderInterface<v1::ExportChunk>> reader =
      connection.stub->ExportObject(&context, request);
  v1::ExportChunk chunk;
  uint64_t bytes = 0;
  while (reader->Read(&chunk)) {
    const std::string& data = chunk.data();
    size_t written = 0;
    while (written < data.size()) {
      const ssize_t n = ::write(fd, data.data() + written, data.size() - written);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        context.TryCancel();
        reader->Finish();
        return fail(absl::InternalError(absl::StrCat("writing ", temporary, ": ", std::strerror(errno))));
      }
      written += static_cast<size_t>(n);
    }
    bytes += data.size();
  }
  if (absl::Status s = connection.Check(reader->Finish()); !s.ok()) return fail(s);
  if (bytes == 0) {
    return fail(absl::DataLossError(absl::StrCat("the coordinator sent no data for object ", args.id)));
  }
  if (::fsync(fd) != 0) {
    return fail(absl::InternalError(absl::StrCat("fsync ", temporary, ": ", std::strerror(errno))));
  }
  ::close(fd);
  std::error_code ec;
  std::filesystem::rename(temporary, args.out, ec);
  if (ec) {
    std::filesystem::remove(temporary);
    return absl::InternalError(absl::StrCat("renaming ", temporary, " to ", args.out, ": ", ec.message()));
  }
  if (args.json) {
    std::cout << nlohmann::json{{"id", args.id}, {"out", args.out}, {"bytes", bytes}}.dump() << "\n";
    return absl::OkStatus();
  }
  std::printf("wrote object %llu (%s) to %s\n", static_cast<unsigned long long>(args.id),
              HumanBytes(bytes).c_str(), args.out.c_str());
  return absl::OkStatus();
}

void AddSource(CLI::App* sub, ObjectsArgs* args) {
  sub->add_option("--data-dir", args->data_dir,
                  "A store (lrod run's --data-dir, or a coordinator's, readable while it runs) or a "
                  "results folder written by --export");
  args->coordinator.Add(sub, /*required=*/false);
}

absl::Status Export(const ObjectsArgs& args) {
  if (args.data_dir.empty()) return ExportRemote(args);
  return coordinator::HasStore(args.data_dir) ? ExportStore(args) : ExportLocal(args);
}

// Three orthographic views of the model, through its PLY (from whichever source).
absl::Status Render(const ObjectsArgs& args) {
  ObjectsArgs quiet = args;
  quiet.json = true;
  quiet.out = args.out + ".ply.lrod-tmp";
  {
    // Export prints a line of JSON; keep stdout for our own report.
    std::ostringstream sink;
    std::streambuf* saved = std::cout.rdbuf(sink.rdbuf());
    absl::Status exported = Export(quiet);
    std::cout.rdbuf(saved);
    LROD_RETURN_IF_ERROR(exported);
  }
  absl::StatusOr<results::ColoredCloud> cloud = results::ReadPly(quiet.out);
  std::filesystem::remove(quiet.out);
  LROD_RETURN_IF_ERROR(cloud.status());
  LROD_RETURN_IF_ERROR(client::WriteViews(*cloud, args.out, args.view_pixels));
  if (args.json) {
    std::cout << nlohmann::json{{"id", args.id}, {"out", args.out}, {"points", cloud->points.size()}}.dump() << "\n";
  } else {
    std::printf("rendered object %llu (%zu points) to %s\n", static_cast<unsigned long long>(args.id),
                cloud->points.size(), args.out.c_str());
  }
  return absl::OkStatus();
}

}  // namespace

void AddObjectsCommand(CLI::App& app) {
  CLI::App* objects = app.add_subcommand(
      "objects",
      "List, show and export the discovered objects, from a results folder (--data-dir DIR) or a "
      "running coordinator (--coordinator ADDR): exactly one of the two");
  objects->require_subcommand(1);

  auto* list_args = new ObjectsArgs();
  CLI::App* list = objects->add_subcommand(
      "list",
      "One line per object: id, centroid and size (metres, world frame), candidates, first and "
      "last time seen (s), mean colour, job. Filters combine (all must hold).");
  AddSource(list, list_args);
  list->add_flag("--json", list_args->json,
                 "JSON: {\"objects\": [{id, centroid [3], size [3], candidates, partial_models, "
                 "first_seen, last_seen, color [3], job_id, streams}]} (the last three when known)");
  list->add_option("--stream", list_args->stream, "Only objects seen in this stream (coordinator)");
  list->add_option("--job", list_args->job_id, "Only objects made by this job (coordinator)");
  list_args->seen_after_opt = list->add_option(
      "--seen-after", list_args->seen_after, "Only objects last seen at or after this time (s)");
  list_args->seen_before_opt = list->add_option(
      "--seen-before", list_args->seen_before, "Only objects first seen at or before this time (s)");
  list_args->min_size_opt = list->add_option(
      "--min-size", list_args->min_size, "Only objects whose longest side is at least this (m)");
  list_args->max_size_opt = list->add_option(
      "--max-size", list_args->max_size, "Only objects whose longest side is at most this (m)");
  list->add_option("--color", list_args->color,
                   "Only objects whose mean colour is near this: R,G,B (0-255) or red, green, "
                   "blue, yellow, white, black, gray, orange, purple, brown");
  list_args->tolerance_opt = list->add_option(
      "--color-tolerance", list_args->color_tolerance,
      "Largest RGB distance (Euclidean, 0-255 scale) from --color (default 60)");
  list->add_option("--box", list_args->box,
                   "Only objects whose centroid lies in this world-frame box: X0,Y0,Z0,X1,Y1,Z1 "
                   "(metres, two corners)");
  OnRun(list, [list_args]() -> absl::Status {
    LROD_RETURN_IF_ERROR(CheckSource(*list_args));
    LROD_ASSIGN_OR_RETURN(v1::ObjectFilter filter, FilterFromFlags(*list_args));
    if (list_args->data_dir.empty()) return ListRemote(*list_args, filter);
    return coordinator::HasStore(list_args->data_dir) ? ListStore(*list_args, filter)
                                                      : ListLocal(*list_args, filter);
  });

  auto* show_args = new ObjectsArgs();
  CLI::App* show = objects->add_subcommand(
      "show", "Everything stored about one object, as JSON: the list fields, points, candidate "
              "ids, and (from a coordinator) where it was seen");
  show->add_option("ID", show_args->id, "Object id")->required();
  AddSource(show, show_args);
  show->add_flag("--json", show_args->json, "JSON output (the output is always JSON)");
  OnRun(show, [show_args]() -> absl::Status {
    LROD_RETURN_IF_ERROR(CheckSource(*show_args));
    if (show_args->data_dir.empty()) return ShowRemote(*show_args);
    return coordinator::HasStore(show_args->data_dir) ? ShowStore(*show_args) : ShowLocal(*show_args);
  });

  auto* export_args = new ObjectsArgs();
  CLI::App* exp = objects->add_subcommand(
      "export", "Write one object's model as a binary PLY file of coloured points (Open3D, "
                "MeshLab, CloudCompare read it); the file appears whole or not at all");
  exp->add_option("ID", export_args->id, "Object id")->required();
  AddSource(exp, export_args);
  exp->add_option("--out", export_args->out, "PLY file to write")->required();
  exp->add_flag("--json", export_args->json, "Print {\"id\", \"out\", \"points\" or \"bytes\"}");
  OnRun(exp, [export_args]() -> absl::Status {
    LROD_RETURN_IF_ERROR(CheckSource(*export_args));
    return Export(*export_args);
  });

  auto* render_args = new ObjectsArgs();
  CLI::App* render = objects->add_subcommand(
      "render", "Draw one object's model as an image: three orthographic views side by side (the "
                "world's x-y, x-z and y-z planes), for a look without a point-cloud viewer");
  render->add_option("ID", render_args->id, "Object id")->required();
  AddSource(render, render_args);
  render->add_option("--out", render_args->out, "Image to write (.png, .jpg)")->required();
  render->add_option("--view-pixels", render_args->view_pixels, "Side of each view in pixels")
      ->capture_default_str()->check(CLI::Range(32, 4096));
  render->add_flag("--json", render_args->json, "Print {\"id\", \"out\", \"points\"}");
  OnRun(render, [render_args]() -> absl::Status {
    LROD_RETURN_IF_ERROR(CheckSource(*render_args));
    return Render(*render_args);
  });
}

}  // namespace lrod::cli
