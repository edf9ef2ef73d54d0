// The in-memory Store for unit tests: one ordered map per table behind one mutex. A scan copies
// its range under the lock and visits the copy without it, which is the snapshot the interface
// promises and lets the visitor write to the store.

#include <array>
#include <map>
#include <mutex>
#include <utility>
#include <vector>

#include "storage/store.h"

namespace lrod::storage {
namespace {

constexpr size_t kNumTables = std::size(kAllTables);
// Tables index the array by their enum value.
static_assert(static_cast<size_t>(kAllTables[kNumTables - 1]) == kNumTables - 1);

class MemoryStore final : public Store {
 public:
  absl::Status Write(const WriteBatch& batch, const WriteOptions& /*options*/) override {
    std::lock_guard lock(mutex_);
    for (const WriteBatch::Op& op : batch.ops()) {
      auto& table = tables_[Index(op.table)];
      if (op.value) {
        table.insert_or_assign(op.key, *op.value);
      } else {
        table.erase(op.key);
      }
    }
    return absl::OkStatus();
  }

  absl::StatusOr<std::optional<std::string>> Get(Table table, std::string_view key) const override {
    std::lock_guard lock(mutex_);
    const auto& entries = tables_[Index(table)];
    auto it = entries.find(key);
    if (it == entries.end()) return std::optional<std::string>();
    return std::optional<std::string>(it->second);
  }

  absl::Status Scan(Table table, std::string_view begin, std::string_view end,
                    const ScanVisitor& visit) const override {
    std::vector<std::pair<std::string, std::string>> snapshot;
    {
      std::lock_guard lock(mutex_);
      const auto& entries = tables_[Index(table)];
      auto it = entries.lower_bound(begin);
      for (; it != entries.end() && (end.empty() || it->first < end); ++it) {
        snapshot.emplace_back(*it);
      }
    }
    for (const auto& [key, value] : snapshot) {
      if (!visit(key, value)) break;
    }
    return absl::OkStatus();
  }

  absl::Status Flush() override { return absl::OkStatus(); }

 private:
  static size_t Index(Table table) { return static_cast<size_t>(table); }

  mutable std::mutex mutex_;
  std::array<std::map<std::string, std::string, std::less<>>, kNumTables> tables_;
};

}  // namespace

std::unique_ptr<Store> NewMemoryStore() { return std::make_unique<MemoryStore>(); }

}  // namespace lrod::storage
