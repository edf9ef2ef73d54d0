#include "storage/store.h"

#include "absl/strings/str_cat.h"
#include "storage/keys.h"

namespace lrod::storage {

std::string_view TableName(Table table) {
  switch (table) {
    case Table::kMeta: return "meta";
    case Table::kStreams: return "streams";
    case Table::kFrames: return "frames";
    case Table::kSequences: return "sequences";
    case Table::kJobs: return "jobs";
    case Table::kTasks: return "tasks";
    case Table::kTaskResults: return "task_results";
    case Table::kObjects: return "objects";
    case Table::kObjectModels: return "object_models";
    case Table::kSightings: return "sightings";
    case Table::kPartialModels: return "partial_models";
  }
  return "unknown";
}

void WriteBatch::Put(Table table, std::string key, std::string value) {
  ops_.push_back(Op{table, std::move(key), std::move(value)});
}

void WriteBatch::Delete(Table table, std::string key) {
  ops_.push_back(Op{table, std::move(key), std::nullopt});
}

size_t WriteBatch::ApproximateBytes() const {
  size_t bytes = 0;
  for (const Op& op : ops_) bytes += op.key.size() + (op.value ? op.value->size() : 0) + 8;
  return bytes;
}

absl::Status Store::ScanPrefix(Table table, std::string_view prefix,
                               const ScanVisitor& visit) const {
  const std::string end = PrefixEnd(prefix);
  return Scan(table, prefix, end, visit);
}

absl::Status RocksStoreOptions::Validate() const {
  if (block_cache_bytes == 0) {
    return absl::InvalidArgumentError("RocksStoreOptions.block_cache_bytes must be > 0");
  }
  if (write_buffer_bytes == 0) {
    return absl::InvalidArgumentError("RocksStoreOptions.write_buffer_bytes must be > 0");
  }
  if (max_wal_bytes < write_buffer_bytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        "RocksStoreOptions.max_wal_bytes (", max_wal_bytes,
        ") must be >= write_buffer_bytes (", write_buffer_bytes, ")"));
  }
  return absl::OkStatus();
}

}  // namespace lrod::storage
