#include "coordinator/store_layout.h"

#include <filesystem>
#include <map>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "coordinator/records.h"
#include "proto/convert.h"
#include "proto/ids.h"
#include "proto/object_filter.h"
#include "results/ply.h"

namespace lrod::coordinator {

using storage::Table;

std::string StorePath(const std::string& data_dir) {
  return (std::filesystem::path(data_dir) / "store").string();
}

bool HasStore(const std::string& data_dir) {
  std::error_code ec;
  return std::filesystem::exists(std::filesystem::path(StorePath(data_dir)) / "CURRENT", ec);
}

absl::StatusOr<std::unique_ptr<storage::Store>> OpenDataDir(const std::string& data_dir, bool read_only) {
  if (!read_only) {
    std::error_code ec;
    std::filesystem::create_directories(data_dir, ec);
    if (ec) return absl::InternalError(absl::StrCat("cannot create data directory ", data_dir, ": ", ec.message()));
  } else if (!HasStore(data_dir)) {
    return absl::NotFoundError(absl::StrCat(data_dir, " holds no lrod store (", StorePath(data_dir), ")"));
  }
  storage::RocksStoreOptions options;
  options.read_only = read_only;
  return storage::OpenRocksStore(StorePath(data_dir), options);
}

absl::StatusOr<uint64_t> LatestSucceededJob(const storage::Store& store) {
  uint64_t latest = 0;
  absl::Status error;
  LROD_RETURN_IF_ERROR(store.Scan(Table::kJobs, "", "", [&](std::string_view key, std::string_view value) {
    absl::StatusOr<v1::JobRecord> job = ParseRecord<v1::JobRecord>(value, "jobs", key);
    if (!job.ok()) {
      error = job.status();
      return false;
    }
    if (job->state() == v1::JOB_STATE_SUCCEEDED) latest = job->job_id();
    return true;
  }));
  LROD_RETURN_IF_ERROR(error);
  if (latest == 0) return absl::NotFoundError("the store has no finished job yet");
  return latest;
}

absl::StatusOr<results::RunResults> LoadRunResults(const storage::Store& store, uint64_t job_id,
                                                   bool load_clouds, bool load_candidates) {
  LROD_ASSIGN_OR_RETURN(std::optional<v1::JobRecord> job,
                        ReadRecord<v1::JobRecord>(store, Table::kJobs, keys::Job(job_id)));
  if (!job.has_value()) return absl::NotFoundError(absl::StrCat("no job ", job_id, " in the store"));
  if (job->state() != v1::JOB_STATE_SUCCEEDED) {
    return absl::FailedPreconditionError(absl::StrCat("job ", job_id, " is ",
                                                      v1::JobState_Name(job->state()), ", not SUCCEEDED"));
  }
  results::RunResults out;
  std::string dataset;
  for (const std::string& name : job->streams()) {
    LROD_ASSIGN_OR_RETURN(std::optional<v1::StreamRecord> stream,
                          ReadRecord<v1::StreamRecord>(store, Table::kStreams, keys::Stream(name)));
    if (stream.has_value() && dataset.empty()) dataset = stream->dataset();
  }
  out.run.dataset = dataset;
  out.run.constraints = job->constraints();
  out.run.global_constraints = job->global_constraints();
  try {
    out.run.config = nlohmann::json::parse(job->config_json());
  } catch (const nlohmann::json::exception&) {
    out.run.config = nlohmann::json::object();
  }
  out.run.producer = absl::StrCat("lrod job ", job_id);

  // Kept frames, from the sequences of the job's tasks.
  std::vector<v1::TaskRecord> tasks;
  absl::Status error;
  LROD_RETURN_IF_ERROR(store.ScanPrefix(Table::kTasks, keys::JobPrefix(job_id), [&](std::string_view key, std::string_view value) {
    absl::StatusOr<v1::TaskRecord> t = ParseRecord<v1::TaskRecord>(value, "tasks", key);
    if (!t.ok()) {
      error = t.status();
      return false;
    }
    tasks.push_back(std::move(*t));
    return true;
  }));
  LROD_RETURN_IF_ERROR(error);
  for (const v1::TaskRecord& t : tasks) {
    for (uint64_t sequence_id : t.sequence_ids()) {
      LROD_ASSIGN_OR_RETURN(std::optional<v1::SequenceRecord> seq,
                            ReadRecord<v1::SequenceRecord>(store, Table::kSequences,
                                                           keys::Sequence(t.stream(), sequence_id)));
      if (!seq.has_value()) {
        return absl::DataLossError(absl::StrCat("job ", job_id, ": sequence ", sequence_id, " of stream '",
                                                t.stream(), "' is missing"));
      }
      for (int i = 0; i < seq->frame_indices_size(); ++i) {
        out.frames.push_back({wire::JobFrameId(t.stream_ordinal(), seq->frame_indices(i)),
                              seq->frame_timestamps(i),
                              wire::JobSequenceId(t.stream_ordinal(), seq->sequence_id())});
      }
    }
  }
  std::sort(out.frames.begin(), out.frames.end(),
            [](const results::KeptFrame& a, const results::KeptFrame& b) { return a.index < b.index; });

  // Objects.
  std::map<uint64_t, uint64_t> object_of_candidate;
  for (uint64_t i = 0; i < job->objects(); ++i) {
    const uint64_t id = job->first_object_id() + i;
    LROD_ASSIGN_OR_RETURN(std::optional<v1::ObjectRecord> obj,
                          ReadRecord<v1::ObjectRecord>(store, Table::kObjects, keys::Object(id)));
    if (!obj.has_value()) return absl::DataLossError(absl::StrCat("job ", job_id, ": object ", id, " is missing"));
    results::ObjectRecord r;
    r.id = id;
    r.candidate_ids.assign(obj->candidate_ids().begin(), obj->candidate_ids().end());
    r.partial_models = static_cast<uint32_t>(obj->partial_model_ids_size());
    const v1::ObjectSummary& s = obj->summary();
    if (s.centroid_size() == 3) r.centroid = Eigen::Vector3d(s.centroid(0), s.centroid(1), s.centroid(2));
    if (s.size_size() == 3) r.size = Eigen::Vector3d(s.size(0), s.size(1), s.size(2));
    r.first_seen = s.first_seen();
    r.last_seen = s.last_seen();
    if (load_clouds) {
      LROD_ASSIGN_OR_RETURN(std::optional<v1::PointModelData> model,
                            ReadRecord<v1::PointModelData>(store, Table::kObjectModels, keys::Object(id)));
      if (model.has_value()) {
        LROD_ASSIGN_OR_RETURN(discovery::PointModel points, wire::FromProto(*model));
        r.cloud.points = std::move(points.points);
        r.cloud.colors = std::move(points.colors);
      }
    }
    for (uint64_t c : r.candidate_ids) object_of_candidate[c] = id;
    out.objects.push_back(std::move(r));
  }

  // Member candidates with their masks.
  if (!load_candidates) return out;
  LROD_RETURN_IF_ERROR(store.ScanPrefix(Table::kTaskResults, keys::JobPrefix(job_id), [&](std::string_view key, std::string_view value) {
    absl::StatusOr<v1::TaskResultRecord> r = ParseRecord<v1::TaskResultRecord>(value, "task_results", key);
    if (!r.ok()) {
      error = r.status();
      return false;
    }
    for (const v1::MemberCandidateData& m : r->result().members()) {
      results::CandidateRecord c;
      c.id = m.id();
      c.frame_index = m.frame_index();
      c.timestamp = m.timestamp();
      c.image_width = m.width();
      c.image_height = m.height();
      absl::StatusOr<std::vector<uint32_t>> pixels = results::DecodeMaskRuns(
          {m.mask_runs().begin(), m.mask_runs().end()},
          static_cast<uint64_t>(m.width()) * static_cast<uint64_t>(m.height()));
      if (!pixels.ok()) {
        error = absl::DataLossError(absl::StrCat("candidate ", m.id(), ": ", pixels.status().message()));
        return false;
      }
      c.pixels = std::move(*pixels);
      if (auto it = object_of_candidate.find(c.id); it != object_of_candidate.end()) c.object_id = it->second;
      out.candidates.push_back(std::move(c));
    }
    return true;
  }));
  LROD_RETURN_IF_ERROR(error);
  std::sort(out.candidates.begin(), out.candidates.end(),
            [](const results::CandidateRecord& a, const results::CandidateRecord& b) { return a.id < b.id; });
  return out;
}

}  // namespace lrod::coordinator

namespace lrod::coordinator {

absl::StatusOr<results::RunResults> ReadDataDir(const std::string& dir, bool load_clouds, uint64_t job_id) {
  if (!HasStore(dir)) {
    if (job_id != 0) return absl::InvalidArgumentError(absl::StrCat(dir, " is a results folder: it has no jobs"));
    results::ReadOptions read;
    read.load_clouds = load_clouds;
    return results::ReadResults(dir, read);
  }
  LROD_ASSIGN_OR_RETURN(std::unique_ptr<storage::Store> store, OpenDataDir(dir, /*read_only=*/true));
  if (job_id == 0) {
    absl::StatusOr<uint64_t> latest = LatestSucceededJob(*store);
    if (!latest.ok()) return absl::NotFoundError(absl::StrCat(dir, ": ", latest.status().message()));
    job_id = *latest;
  }
  return LoadRunResults(*store, job_id, load_clouds);
}

}  // namespace lrod::coordinator

namespace lrod::coordinator {

absl::StatusOr<std::vector<v1::ObjectSummary>> ListStoredObjects(const storage::Store& store,
                                                                 const v1::ObjectFilter& filter) {
  LROD_RETURN_IF_ERROR(wire::ValidateObjectFilter(filter));
  std::vector<v1::ObjectSummary> out;
  absl::Status parse_error;
  LROD_RETURN_IF_ERROR(store.Scan(Table::kObjects, "", "", [&](std::string_view key, std::string_view value) {
    absl::StatusOr<v1::ObjectRecord> r = ParseRecord<v1::ObjectRecord>(value, "objects", key);
    if (!r.ok()) {
      parse_error = r.status();
      return false;
    }
    if (wire::ObjectMatches(r->summary(), filter)) out.push_back(r->summary());
    return true;
  }));
  LROD_RETURN_IF_ERROR(parse_error);
  return out;
}

absl::StatusOr<v1::ObjectDetail> GetStoredObject(const storage::Store& store, uint64_t object_id) {
  LROD_ASSIGN_OR_RETURN(std::optional<v1::ObjectRecord> r,
                        ReadRecord<v1::ObjectRecord>(store, Table::kObjects, keys::Object(object_id)));
  if (!r.has_value()) return absl::NotFoundError(absl::StrCat("no object ", object_id));
  v1::ObjectDetail detail;
  *detail.mutable_summary() = r->summary();
  *detail.mutable_sightings() = r->sightings();
  *detail.mutable_candidate_ids() = r->candidate_ids();
  return detail;
}

absl::StatusOr<std::string> StoredObjectPly(const storage::Store& store, uint64_t object_id) {
  LROD_ASSIGN_OR_RETURN(std::optional<v1::PointModelData> data,
                        ReadRecord<v1::PointModelData>(store, Table::kObjectModels, keys::Object(object_id)));
  if (!data.has_value()) return absl::NotFoundError(absl::StrCat("no object ", object_id));
  LROD_ASSIGN_OR_RETURN(discovery::PointModel model, wire::FromProto(*data));
  results::ColoredCloud cloud;
  cloud.points = std::move(model.points);
  cloud.colors = std::move(model.colors);
  return results::EncodePly(cloud, absl::StrCat("lrod object ", object_id));
}

}  // namespace lrod::coordinator
