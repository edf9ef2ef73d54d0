// The RocksDB Store: one column family per Table, one LRU block cache shared by all of them (it
// also holds the index and filter blocks, so read memory is bounded by block_cache_bytes
// whatever the size of the database). The only file that includes RocksDB headers.

#include <algorithm>
#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include <rocksdb/cache.h>
#include <rocksdb/db.h>
#include <rocksdb/filter_policy.h>
#include <rocksdb/options.h>
#include <rocksdb/table.h>
#include <rocksdb/write_batch.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "storage/store.h"

namespace lrod::storage {
namespace {

namespace fs = std::filesystem;

constexpr size_t kNumTables = std::size(kAllTables);

rocksdb::Slice ToSlice(std::string_view s) { return rocksdb::Slice(s.data(), s.size()); }

// RocksDB reports a held LOCK file as an IO error: "While lock file: <path>/LOCK: Resource
// temporarily unavailable" (another process) or "lock hold by current process" (this one).
bool IsLockError(const rocksdb::Status& s) {
  return s.IsIOError() && (absl::StrContains(s.ToString(), "lock file") ||
                           absl::StrContains(s.ToString(), "lock hold"));
}

// `context` names the store and the operation ("RocksDB store /d: get frames").
absl::Status FromRocks(const rocksdb::Status& s, std::string_view context) {
  if (s.ok()) return absl::OkStatus();
  const std::string message = absl::StrCat(std::string(context), ": ", s.ToString());
  switch (s.code()) {
    case rocksdb::Status::kNotFound: return absl::NotFoundError(message);
    case rocksdb::Status::kCorruption: return absl::DataLossError(message);
    case rocksdb::Status::kNotSupported: return absl::UnimplementedError(message);
    case rocksdb::Status::kInvalidArgument: return absl::InvalidArgumentError(message);
    case rocksdb::Status::kIOError:
      if (s.IsNoSpace()) return absl::ResourceExhaustedError(message);
      return absl::InternalError(message);
    case rocksdb::Status::kShutdownInProgress:
    case rocksdb::Status::kTimedOut:
    case rocksdb::Status::kBusy:
    case rocksdb::Status::kTryAgain: return absl::UnavailableError(message);
    case rocksdb::Status::kAborted: return absl::AbortedError(message);
    case rocksdb::Status::kColumnFamilyDropped: return absl::FailedPreconditionError(message);
    default: return absl::InternalError(message);
  }
}

class RocksStore final : public Store {
 public:
  RocksStore(std::string path, bool read_only, std::unique_ptr<rocksdb::DB> db,
             std::vector<rocksdb::ColumnFamilyHandle*> all_handles,
             std::array<rocksdb::ColumnFamilyHandle*, kNumTables> tables)
      : path_(std::move(path)),
        read_only_(read_only),
        db_(std::move(db)),
        all_handles_(std::move(all_handles)),
        tables_(tables) {}

  ~RocksStore() override {
    for (rocksdb::ColumnFamilyHandle* handle : all_handles_) {
      db_->DestroyColumnFamilyHandle(handle).PermitUncheckedError();
    }
    db_->Close().PermitUncheckedError();
  }

  absl::Status Write(const WriteBatch& batch, const WriteOptions& options) override {
    if (read_only_) {
      return absl::FailedPreconditionError(
          absl::StrCat("RocksDB store ", path_, " is open read-only: writes are refused"));
    }
    if (batch.empty()) return absl::OkStatus();
    rocksdb::WriteBatch rocks_batch(batch.ApproximateBytes());
    for (const WriteBatch::Op& op : batch.ops()) {
      rocksdb::ColumnFamilyHandle* cf = tables_[Index(op.table)];
      rocksdb::Status s = op.value ? rocks_batch.Put(cf, ToSlice(op.key), ToSlice(*op.value))
                                   : rocks_batch.Delete(cf, ToSlice(op.key));
      if (!s.ok()) return FromRocks(s, Context("batch", op.table));
    }
    rocksdb::WriteOptions write_options;
    write_options.sync = options.sync;
    return FromRocks(db_->Write(write_options, &rocks_batch), Context("write", std::nullopt));
  }

  absl::StatusOr<std::optional<std::string>> Get(Table table, std::string_view key) const override {
    rocksdb::ColumnFamilyHandle* cf = tables_[Index(table)];
    if (cf == nullptr) return std::optional<std::string>();  // read-only, table never created
    rocksdb::PinnableSlice value;
    rocksdb::Status s = db_->Get(rocksdb::ReadOptions(), cf, ToSlice(key), &value);
    if (s.IsNotFound()) return std::optional<std::string>();
    if (!s.ok()) return FromRocks(s, Context("get", table));
    return std::optional<std::string>(value.ToString());
  }

  absl::Status Scan(Table table, std::string_view begin, std::string_view end,
                    const ScanVisitor& visit) const override {
    rocksdb::ColumnFamilyHandle* cf = tables_[Index(table)];
    if (cf == nullptr) return absl::OkStatus();
    rocksdb::ReadOptions read_options;
    // An iterator reads the implicit snapshot taken when it is created: writes made during the
    // scan, also from the visitor, are not seen.
    const rocksdb::Slice upper = ToSlice(end);
    if (!end.empty()) read_options.iterate_upper_bound = &upper;
    std::unique_ptr<rocksdb::Iterator> it(db_->NewIterator(read_options, cf));
    for (it->Seek(ToSlice(begin)); it->Valid(); it->Next()) {
      const rocksdb::Slice key = it->key();
      const rocksdb::Slice value = it->value();
      if (!visit(std::string_view(key.data(), key.size()),
                 std::string_view(value.data(), value.size()))) {
        return absl::OkStatus();
      }
    }
    return FromRocks(it->status(), Context("scan", table));
  }

  absl::Status Flush() override {
    if (read_only_) return absl::OkStatus();  // nothing was written
    if (rocksdb::Status s = db_->FlushWAL(/*sync=*/true); !s.ok()) {
      return FromRocks(s, Context("sync the write-ahead log", std::nullopt));
    }
    // Memtables to table files, so the next open has no log to replay.
    return FromRocks(db_->Flush(rocksdb::FlushOptions(), all_handles_),
                     Context("flush", std::nullopt));
  }

 private:
  static size_t Index(Table table) { return static_cast<size_t>(table); }

  std::string Context(std::string_view operation, std::optional<Table> table) const {
    return absl::StrCat("RocksDB store ", path_, ": ", std::string(operation),
                        table ? absl::StrCat(" ", std::string(TableName(*table))) : "");
  }

  const std::string path_;
  const bool read_only_;
  std::unique_ptr<rocksdb::DB> db_;
  std::vector<rocksdb::ColumnFamilyHandle*> all_handles_;  // every family opened, for cleanup
  std::array<rocksdb::ColumnFamilyHandle*, kNumTables> tables_;  // nullptr: absent (read-only)
};

// `name`: the family's. The frames family is written uncompressed: its values are raw pixels
// (IMAGE_ENCODING_RAW), on which Snappy saves almost nothing (a 2-minute kitchen store held 670 MB
// for 605 MB of pixels) while compressing every flushed block cost about 1% of a run's CPU
// (BENCHMARKS.md, session 28). Tables already written keep their compression; reads follow each
// block's own.
rocksdb::ColumnFamilyOptions FamilyOptions(const RocksStoreOptions& options,
                                           const std::shared_ptr<rocksdb::Cache>& cache,
                                           std::string_view name) {
  rocksdb::BlockBasedTableOptions table;
  table.block_cache = cache;
  table.cache_index_and_filter_blocks = true;
  table.pin_l0_filter_and_index_blocks_in_cache = true;
  table.filter_policy.reset(rocksdb::NewBloomFilterPolicy(10));
  rocksdb::ColumnFamilyOptions family;
  family.write_buffer_size = options.write_buffer_bytes;
  family.table_factory.reset(rocksdb::NewBlockBasedTableFactory(table));
  if (name == TableName(Table::kFrames)) family.compression = rocksdb::kNoCompression;
  return family;
}

}  // namespace

absl::StatusOr<std::unique_ptr<Store>> OpenRocksStore(const std::string& path,
                                                     const RocksStoreOptions& options) {
  if (absl::Status valid = options.Validate(); !valid.ok()) return valid;
  const std::string where = absl::StrCat("RocksDB store ", path);
  const bool may_create = options.create_if_missing && !options.read_only;

  std::error_code error;
  const bool dir_exists = fs::is_directory(path, error);
  const bool db_exists = dir_exists && fs::exists(fs::path(path) / "CURRENT", error);
  if (!db_exists && !may_create) {
    return absl::NotFoundError(absl::StrCat(
        where, ": ", dir_exists ? "the directory holds no database" : "no such directory",
        options.read_only ? " (opened read-only)" : " (create_if_missing is false)"));
  }
  if (!dir_exists) {
    fs::create_directories(path, error);
    if (error) {
      return absl::PermissionDeniedError(
          absl::StrCat(where, ": cannot create the directory: ", error.message()));
    }
  }

  rocksdb::DBOptions db_options;
  db_options.create_if_missing = may_create;
  db_options.create_missing_column_families = may_create;
  db_options.keep_log_file_num = 4;  // RocksDB's own LOG files
  db_options.max_total_wal_size = options.max_wal_bytes;

  // RocksDB must open every family a database has; read-only may open a subset.
  std::vector<std::string> existing;
  if (db_exists) {
    rocksdb::Status s = rocksdb::DB::ListColumnFamilies(db_options, path, &existing);
    if (!s.ok()) return FromRocks(s, absl::StrCat(where, ": list column families"));
  }
  auto exists = [&](std::string_view name) {
    return std::find(existing.begin(), existing.end(), name) != existing.end();
  };
  std::vector<std::string> names = {rocksdb::kDefaultColumnFamilyName};
  for (Table table : kAllTables) {
    if (!options.read_only || exists(TableName(table))) names.emplace_back(TableName(table));
  }
  if (!options.read_only) {
    for (const std::string& name : existing) {
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  }

  const std::shared_ptr<rocksdb::Cache> cache = rocksdb::NewLRUCache(options.block_cache_bytes);
  std::vector<rocksdb::ColumnFamilyDescriptor> descriptors;
  for (const std::string& name : names) {
    descriptors.emplace_back(name, FamilyOptions(options, cache, name));
  }

  std::vector<rocksdb::ColumnFamilyHandle*> handles;
  rocksdb::DB* raw_db = nullptr;
  rocksdb::Status s =
      options.read_only
          ? rocksdb::DB::OpenForReadOnly(db_options, path, descriptors, &handles, &raw_db)
          : rocksdb::DB::Open(db_options, path, descriptors, &handles, &raw_db);
  if (IsLockError(s)) {
    return absl::UnavailableError(absl::StrCat(
        where, " is locked by another process (is a coordinator running on this data "
               "directory? stop it, or open the store read-only): ", s.ToString()));
  }
  if (s.IsInvalidArgument() && absl::StrContains(s.ToString(), "does not exist")) {
    return absl::NotFoundError(absl::StrCat(where, ": ", s.ToString()));
  }
  if (!s.ok()) return FromRocks(s, absl::StrCat(where, ": open"));
  std::unique_ptr<rocksdb::DB> db(raw_db);

  std::array<rocksdb::ColumnFamilyHandle*, kNumTables> tables{};
  for (rocksdb::ColumnFamilyHandle* handle : handles) {
    for (Table table : kAllTables) {
      if (handle->GetName() == TableName(table)) tables[static_cast<size_t>(table)] = handle;
    }
  }
  return std::unique_ptr<Store>(std::make_unique<RocksStore>(path, options.read_only,
                                                             std::move(db), std::move(handles),
                                                             tables));
}

}  // namespace lrod::storage
