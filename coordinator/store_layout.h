#pragma once
// The data directory of the service and of `lrod run` (DESIGN.md §4): DIR/store is the RocksDB
// database. What `lrod eval`, `lrod objects --data-dir` and `--export` read from it: a job's
// results in the results format (docs/FORMATS.md), so every reader of that format works on the
// store as on an exported folder.

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "proto/lrod.pb.h"
#include "results/results.h"
#include "storage/store.h"

namespace lrod::coordinator {

std::string StorePath(const std::string& data_dir);
// True when `data_dir` holds a store (as opposed to an exported results folder).
bool HasStore(const std::string& data_dir);
// Opens DIR/store, creating DIR when missing (unless read_only, which also works while a
// coordinator holds the store).
absl::StatusOr<std::unique_ptr<storage::Store>> OpenDataDir(const std::string& data_dir,
                                                           bool read_only = false);

// The most recent job that SUCCEEDED; NOT_FOUND when there is none.
absl::StatusOr<uint64_t> LatestSucceededJob(const storage::Store& store);

// The job's kept frames, its member candidates with their masks and object ids (when
// load_candidates), and its objects (with their points when load_clouds). FAILED_PRECONDITION
// unless the job SUCCEEDED.
absl::StatusOr<results::RunResults> LoadRunResults(const storage::Store& store, uint64_t job_id,
                                                   bool load_clouds = true, bool load_candidates = true);

}  // namespace lrod::coordinator

namespace lrod::coordinator {

// Object queries on a store, the same for the coordinator's RPCs and for `lrod objects
// --data-dir` on a store opened read-only.
absl::StatusOr<std::vector<v1::ObjectSummary>> ListStoredObjects(const storage::Store& store,
                                                                 const v1::ObjectFilter& filter);
absl::StatusOr<v1::ObjectDetail> GetStoredObject(const storage::Store& store, uint64_t object_id);
// The object's model as a binary PLY.
absl::StatusOr<std::string> StoredObjectPly(const storage::Store& store, uint64_t object_id);

// What `lrod eval`, `lrod objects --data-dir` read: the results of job `job_id` (0 = the latest
// that succeeded) when `dir` holds a store, else the results folder in `dir` (an --export).
absl::StatusOr<results::RunResults> ReadDataDir(const std::string& dir, bool load_clouds = true,
                                                uint64_t job_id = 0);

}  // namespace lrod::coordinator
