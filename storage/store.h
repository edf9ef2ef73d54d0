#pragma once
// The coordinator's persistent state (DESIGN.md §4): one table (a RocksDB column family) per
// kind of record, byte-string keys compared lexicographically (storage/keys.h builds them
// big-endian so scans follow time), protobuf messages as values (proto/lrod.proto, "Stored
// records"). Writes that belong together go through one WriteBatch and are applied atomically.
//
// Two implementations: OpenRocksStore (on disk) and NewMemoryStore (for unit tests; the same
// semantics, nothing on disk). Code that uses a Store never includes RocksDB headers.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace lrod::storage {

// One per kind of record; each is a RocksDB column family named TableName(t).
enum class Table {
  kMeta,           // counters (next ids); key "meta"
  kStreams,        // stream name -> StreamRecord
  kFrames,         // stream, sequence, index -> FrameData (raw or PNG images)
  kSequences,      // stream, sequence -> SequenceRecord
  kJobs,           // job id -> JobRecord
  kTasks,          // job id, task id -> TaskRecord
  kTaskResults,    // job id, task id -> TaskResultRecord (the partial models of a done task)
  kObjects,        // object id -> ObjectRecord (summary, members, sightings)
  kObjectModels,   // object id -> PointModelData (the points, apart so listing never reads them)
  kSightings,      // stream, first seen, object id -> Sighting
  kPartialModels,  // job id, partial model id -> PointModelData (apart from the task results, so
                   // the global step reads the descriptors without the points)
};
inline constexpr Table kAllTables[] = {Table::kMeta,        Table::kStreams, Table::kFrames,
                                       Table::kSequences,   Table::kJobs,    Table::kTasks,
                                       Table::kTaskResults, Table::kObjects, Table::kObjectModels,
                                       Table::kSightings,   Table::kPartialModels};
// "meta", "streams", "frames", ... (RocksDB column family names).
std::string_view TableName(Table table);

// Puts and deletes applied together or not at all, in the order added.
class WriteBatch {
 public:
  struct Op {
    Table table;
    std::string key;
    std::optional<std::string> value;  // none = delete
  };
  void Put(Table table, std::string key, std::string value);
  void Delete(Table table, std::string key);
  const std::vector<Op>& ops() const { return ops_; }
  bool empty() const { return ops_.empty(); }
  size_t ApproximateBytes() const;

 private:
  std::vector<Op> ops_;
};

struct WriteOptions {
  // Wait until the write is on stable storage (fsync of the write-ahead log) before returning.
  // What the coordinator acknowledges to a client or worker is written with sync = true.
  // Default true.
  bool sync = true;
};

// Called for each entry of a scan in key order; return false to stop early.
using ScanVisitor = std::function<bool(std::string_view key, std::string_view value)>;

class Store {
 public:
  virtual ~Store() = default;

  // Applies the batch atomically. An empty batch is OK and does nothing.
  virtual absl::Status Write(const WriteBatch& batch, const WriteOptions& options) = 0;
  absl::Status Write(const WriteBatch& batch) { return Write(batch, WriteOptions{}); }

  // The value under `key`, std::nullopt when absent.
  virtual absl::StatusOr<std::optional<std::string>> Get(Table table, std::string_view key) const = 0;

  // Visits the entries with begin <= key < end in ascending key order; an empty `end` means no
  // upper bound. Sees a consistent snapshot taken when the scan starts: writes made during the
  // scan (also from the visitor) are not seen.
  virtual absl::Status Scan(Table table, std::string_view begin, std::string_view end,
                            const ScanVisitor& visit) const = 0;
  // Scan over the keys that start with `prefix`.
  absl::Status ScanPrefix(Table table, std::string_view prefix, const ScanVisitor& visit) const;

  // Makes everything written so far durable (for shutdown; writes with sync = true already are).
  virtual absl::Status Flush() = 0;
};

// An empty store in memory. Thread-safe, like the RocksDB one.
std::unique_ptr<Store> NewMemoryStore();

struct RocksStoreOptions {
  // Create the database (and its column families) when the directory has none. Default true.
  bool create_if_missing = true;
  // Open without taking the lock, so that `lrod objects list --data-dir` and `lrod eval` can
  // read while a coordinator runs; every write then fails with FAILED_PRECONDITION. Default false.
  bool read_only = false;
  // Block cache size: bounds the memory reads use, whatever the size of the database.
  // Default 64 MiB. Must be > 0.
  uint64_t block_cache_bytes = 64ull << 20;
  // Write buffer (memtable) size per column family. Default 16 MiB. Must be > 0.
  uint64_t write_buffer_bytes = 16ull << 20;
  // Write-ahead log kept at most, bytes: a log file is deleted only when every column family
  // has flushed what it holds, so one rarely written family (jobs, tasks) kept every log of the
  // frames since the start, half the store on disk. Past this total RocksDB flushes the
  // families that pin the oldest log. Default 128 MiB. Must be >= write_buffer_bytes.
  uint64_t max_wal_bytes = 128ull << 20;

  absl::Status Validate() const;
};

// Opens (or creates) the RocksDB database in `path`. Errors name the path: NOT_FOUND when it
// does not exist and create_if_missing is false (or read_only); UNAVAILABLE when another
// process holds its lock ("is a coordinator running on this data directory?"); DATA_LOSS when
// RocksDB reports corruption.
absl::StatusOr<std::unique_ptr<Store>> OpenRocksStore(const std::string& path,
                                                     const RocksStoreOptions& options = {});

}  // namespace lrod::storage
