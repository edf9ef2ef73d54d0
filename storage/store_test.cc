#include "storage/store.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "storage/keys.h"

namespace lrod::storage {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using Entries = std::vector<std::pair<std::string, std::string>>;

// A fresh directory, removed with everything in it. In memory (/dev/shm) where there is one:
// the tests check what the store does, not the disk, and each fsync of a real disk here costs
// about 10 ms (4.7 s for this binary against 1.4 s).
class TempDir {
 public:
  TempDir() {
    std::error_code error;
    const fs::path base =
        fs::is_directory("/dev/shm", error) ? fs::path("/dev/shm") : fs::temp_directory_path();
    std::string pattern = (base / "lrod_store_test_XXXXXX").string();
    path_ = mkdtemp(pattern.data());
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Small caches and buffers: the tests write little and run fast.
RocksStoreOptions SmallOptions() {
  RocksStoreOptions options;
  options.block_cache_bytes = 1 << 20;
  options.write_buffer_bytes = 1 << 20;
  return options;
}

enum class Kind { kMemory, kRocks };

class StoreTest : public ::testing::TestWithParam<Kind> {
 protected:
  void SetUp() override { store_ = Open(); }

  std::unique_ptr<Store> Open() {
    if (GetParam() == Kind::kMemory) return NewMemoryStore();
    absl::StatusOr<std::unique_ptr<Store>> store = OpenRocksStore(db_path(), SmallOptions());
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? std::move(*store) : nullptr;
  }
  std::string db_path() const { return (dir_.path() / "db").string(); }

  void Put(Table table, std::string key, std::string value) {
    WriteBatch batch;
    batch.Put(table, std::move(key), std::move(value));
    ASSERT_TRUE(store_->Write(batch).ok());
  }
  std::optional<std::string> Get(Table table, std::string_view key) {
    absl::StatusOr<std::optional<std::string>> value = store_->Get(table, key);
    EXPECT_TRUE(value.ok()) << value.status();
    return value.ok() ? *value : std::nullopt;
  }
  Entries ScanAll(Table table, std::string_view begin, std::string_view end) {
    Entries out;
    absl::Status s = store_->Scan(table, begin, end, [&](std::string_view k, std::string_view v) {
      out.emplace_back(std::string(k), std::string(v));
      return true;
    });
    EXPECT_TRUE(s.ok()) << s;
    return out;
  }

  TempDir dir_;
  std::unique_ptr<Store> store_;
};

TEST_P(StoreTest, PutGetDelete) {
  EXPECT_EQ(Get(Table::kJobs, "j1"), std::nullopt);
  Put(Table::kJobs, "j1", "first");
  EXPECT_EQ(Get(Table::kJobs, "j1"), "first");
  Put(Table::kJobs, "j1", "second");  // overwrite
  EXPECT_EQ(Get(Table::kJobs, "j1"), "second");
  WriteBatch batch;
  batch.Delete(Table::kJobs, "j1");
  batch.Delete(Table::kJobs, "never-written");  // deleting an absent key is fine
  ASSERT_TRUE(store_->Write(batch).ok());
  EXPECT_EQ(Get(Table::kJobs, "j1"), std::nullopt);
}

TEST_P(StoreTest, BinaryKeysAndValuesWithZeros) {
  const std::string key("\0k\0", 3), value("\0\xFFv\0", 4);
  Put(Table::kFrames, key, value);
  EXPECT_EQ(Get(Table::kFrames, key), value);
  EXPECT_EQ(Get(Table::kFrames, std::string_view("\0k", 2)), std::nullopt);
}

TEST_P(StoreTest, EmptyBatchIsOk) {
  WriteBatch batch;
  EXPECT_TRUE(batch.empty());
  EXPECT_TRUE(store_->Write(batch).ok());
}

TEST_P(StoreTest, BatchAppliesItsOpsTogetherInOrder) {
  Put(Table::kTasks, "old", "x");
  WriteBatch batch;
  batch.Put(Table::kTasks, "a", "1");
  batch.Put(Table::kJobs, "job", "j");
  batch.Delete(Table::kTasks, "old");
  batch.Put(Table::kTasks, "same", "put-then-deleted");
  batch.Delete(Table::kTasks, "same");
  batch.Delete(Table::kTasks, "again");
  batch.Put(Table::kTasks, "again", "deleted-then-put");
  batch.Put(Table::kTasks, "twice", "1");
  batch.Put(Table::kTasks, "twice", "2");
  EXPECT_EQ(batch.ops().size(), 9u);
  EXPECT_GT(batch.ApproximateBytes(), 0u);
  ASSERT_TRUE(store_->Write(batch, WriteOptions{.sync = false}).ok());
  EXPECT_EQ(ScanAll(Table::kTasks, "", ""),
            (Entries{{"a", "1"}, {"again", "deleted-then-put"}, {"twice", "2"}}));
  EXPECT_EQ(Get(Table::kJobs, "job"), "j");
}

// Readers never see part of a batch. Each batch writes generation g to tasks, then to jobs; a
// store that applied the ops one by one would briefly hold tasks = g, jobs = g - 1, which a
// reader that reads tasks first and jobs second would catch as jobs < tasks.
TEST_P(StoreTest, ConcurrentReaderSeesWholeBatches) {
  Put(Table::kJobs, "g", "0");
  Put(Table::kTasks, "g", "0");
  std::atomic<bool> stop = false;
  std::atomic<int> torn = 0;
  std::atomic<int> reads = 0;
  std::thread reader([&] {
    while (!stop) {
      const int tasks = std::stoi(**store_->Get(Table::kTasks, "g"));
      const int jobs = std::stoi(**store_->Get(Table::kJobs, "g"));
      if (jobs < tasks) ++torn;
      ++reads;
    }
  });
  for (int generation = 1; generation <= 300; ++generation) {
    WriteBatch batch;
    batch.Put(Table::kTasks, "g", std::to_string(generation));
    batch.Put(Table::kJobs, "g", std::to_string(generation));
    ASSERT_TRUE(store_->Write(batch, WriteOptions{.sync = false}).ok());
  }
  stop = true;
  reader.join();
  EXPECT_EQ(torn, 0) << "of " << reads << " reads";
  EXPECT_EQ(Get(Table::kTasks, "g"), "300");
}

TEST_P(StoreTest, ScanHonoursBoundsInKeyOrder) {
  for (std::string key : {"d", "b", "a", "c", "e"}) Put(Table::kStreams, key, "v" + key);
  EXPECT_EQ(ScanAll(Table::kStreams, "b", "d"), (Entries{{"b", "vb"}, {"c", "vc"}}));
  EXPECT_EQ(ScanAll(Table::kStreams, "bb", ""), (Entries{{"c", "vc"}, {"d", "vd"}, {"e", "ve"}}));
  EXPECT_EQ(ScanAll(Table::kStreams, "", "b"), (Entries{{"a", "va"}}));
  EXPECT_EQ(ScanAll(Table::kStreams, "", "").size(), 5u);
  EXPECT_TRUE(ScanAll(Table::kStreams, "d", "b").empty());  // begin after end
  EXPECT_TRUE(ScanAll(Table::kStreams, "c", "c").empty());
  EXPECT_TRUE(ScanAll(Table::kStreams, "f", "").empty());
}

TEST_P(StoreTest, ScanFollowsBigEndianKeys) {
  // Sequences 1, 2, 256 of stream "s" and one of stream "s2": numeric order, stream first.
  for (uint64_t sequence : {256u, 2u, 1u}) {
    Put(Table::kSequences, KeyBuilder().Str("s").U64(sequence).Build(), std::to_string(sequence));
  }
  Put(Table::kSequences, KeyBuilder().Str("s2").U64(0).Build(), "other");
  std::vector<std::string> values;
  ASSERT_TRUE(store_
                  ->ScanPrefix(Table::kSequences, KeyBuilder().Str("s").Build(),
                               [&](std::string_view, std::string_view v) {
                                 values.emplace_back(v);
                                 return true;
                               })
                  .ok());
  EXPECT_EQ(values, (std::vector<std::string>{"1", "2", "256"}));
}

TEST_P(StoreTest, ScanPrefixAndEarlyStop) {
  for (std::string key : {"job1/t1", "job1/t2", "job1/t3", "job10/t1", "job2/t1"}) {
    Put(Table::kTasks, key, key);
  }
  std::vector<std::string> keys;
  ASSERT_TRUE(store_
                  ->ScanPrefix(Table::kTasks, "job1/",
                               [&](std::string_view k, std::string_view) {
                                 keys.emplace_back(k);
                                 return keys.size() < 2;  // stop after the second
                               })
                  .ok());
  EXPECT_EQ(keys, (std::vector<std::string>{"job1/t1", "job1/t2"}));
  keys.clear();
  ASSERT_TRUE(store_
                  ->ScanPrefix(Table::kTasks, "job1",
                               [&](std::string_view k, std::string_view) {
                                 keys.emplace_back(k);
                                 return true;
                               })
                  .ok());
  EXPECT_EQ(keys.size(), 4u);  // job1/... and job10/...
}

TEST_P(StoreTest, ScanPrefixOfHighBytes) {
  const std::string prefix = "\xFF\xFF";
  Put(Table::kMeta, prefix + "a", "1");
  Put(Table::kMeta, "\xFF\xFE", "2");
  Entries found;
  ASSERT_TRUE(store_
                  ->ScanPrefix(Table::kMeta, prefix,
                               [&](std::string_view k, std::string_view v) {
                                 found.emplace_back(std::string(k), std::string(v));
                                 return true;
                               })
                  .ok());
  EXPECT_EQ(found, (Entries{{prefix + "a", "1"}}));
}

TEST_P(StoreTest, ScanSeesASnapshot) {
  Put(Table::kFrames, "a", "1");
  Put(Table::kFrames, "c", "3");
  std::vector<std::string> seen;
  ASSERT_TRUE(store_
                  ->Scan(Table::kFrames, "", "",
                         [&](std::string_view k, std::string_view v) {
                           seen.push_back(std::string(k) + "=" + std::string(v));
                           if (k == "a") {
                             // Writes from inside the scan: not seen by it.
                             WriteBatch batch;
                             batch.Put(Table::kFrames, "b", "2");
                             batch.Put(Table::kFrames, "c", "changed");
                             batch.Put(Table::kFrames, "d", "4");
                             EXPECT_TRUE(store_->Write(batch, WriteOptions{.sync = false}).ok());
                           }
                           return true;
                         })
                  .ok());
  EXPECT_EQ(seen, (std::vector<std::string>{"a=1", "c=3"}));
  EXPECT_EQ(ScanAll(Table::kFrames, "", "").size(), 4u);
  EXPECT_EQ(Get(Table::kFrames, "c"), "changed");
}

TEST_P(StoreTest, TablesAreIndependent) {
  for (Table table : kAllTables) Put(table, "same-key", std::string(TableName(table)));
  for (Table table : kAllTables) {
    EXPECT_EQ(Get(table, "same-key"), std::string(TableName(table)));
    EXPECT_EQ(ScanAll(table, "", "").size(), 1u) << TableName(table);
  }
  WriteBatch batch;
  batch.Delete(Table::kObjects, "same-key");
  ASSERT_TRUE(store_->Write(batch).ok());
  EXPECT_EQ(Get(Table::kObjects, "same-key"), std::nullopt);
  EXPECT_EQ(Get(Table::kSightings, "same-key"), "sightings");
}

TEST_P(StoreTest, FlushIsOk) {
  Put(Table::kMeta, "meta", "m");
  EXPECT_TRUE(store_->Flush().ok());
  EXPECT_EQ(Get(Table::kMeta, "meta"), "m");
}

INSTANTIATE_TEST_SUITE_P(Store, StoreTest, ::testing::Values(Kind::kMemory, Kind::kRocks),
                         [](const ::testing::TestParamInfo<Kind>& info) {
                           return info.param == Kind::kMemory ? "Memory" : "Rocks";
                         });

TEST(TableName, NamesEveryTableDistinctly) {
  std::set<std::string_view> names;
  for (Table table : kAllTables) names.insert(TableName(table));
  EXPECT_EQ(names.size(), std::size(kAllTables));
  EXPECT_EQ(TableName(Table::kTaskResults), "task_results");
}

TEST(RocksStoreOptions, ValidateNamesTheField) {
  RocksStoreOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.block_cache_bytes = 0;
  EXPECT_THAT(std::string(options.Validate().message()), HasSubstr("block_cache_bytes"));
  options = {};
  options.write_buffer_bytes = 0;
  EXPECT_THAT(std::string(options.Validate().message()), HasSubstr("write_buffer_bytes"));
  options = {};
  options.max_wal_bytes = options.write_buffer_bytes - 1;
  EXPECT_THAT(std::string(options.Validate().message()), HasSubstr("RocksStoreOptions.max_wal_bytes"));
  options.write_buffer_bytes = 0;
  TempDir dir;
  absl::StatusOr<std::unique_ptr<Store>> store = OpenRocksStore(dir.path() / "db", options);
  EXPECT_EQ(store.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(fs::exists(dir.path() / "db"));
}

// A family written once (a job record) must not keep every write-ahead log of a busy one (the
// frames) alive: before max_wal_bytes, 24 MiB of frames left 24 MiB of logs on disk.
TEST(RocksStore, LogsStayBoundedWhileOneFamilyIsIdle) {
  TempDir dir;
  RocksStoreOptions options = SmallOptions();  // 1 MiB write buffers
  options.max_wal_bytes = 2 << 20;
  absl::StatusOr<std::unique_ptr<Store>> store = OpenRocksStore((dir.path() / "db").string(), options);
  ASSERT_TRUE(store.ok()) << store.status();
  WriteBatch job;
  job.Put(Table::kJobs, "job 1", "queued");
  ASSERT_TRUE((*store)->Write(job).ok());
  std::string frame(256 << 10, '\0');
  for (size_t i = 0; i < frame.size(); ++i) frame[i] = static_cast<char>((i * 2654435761u) >> 13);
  uintmax_t largest_logs = 0;
  for (int i = 0; i < 96; ++i) {  // 24 MiB
    WriteBatch batch;
    frame[0] = static_cast<char>(i);
    batch.Put(Table::kFrames, absl::StrCat("frame ", 1000 + i), frame);
    ASSERT_TRUE((*store)->Write(batch).ok());
    uintmax_t logs = 0;
    for (const auto& entry : fs::directory_iterator(dir.path() / "db")) {
      // RocksDB deletes old logs in the background: one listed may be gone when it is sized.
      std::error_code gone;
      const uintmax_t size = entry.path().extension() == ".log" ? entry.file_size(gone) : 0;
      if (!gone) logs += size;
    }
    largest_logs = std::max(largest_logs, logs);
  }
  EXPECT_LT(largest_logs, uintmax_t{8} << 20);
  absl::StatusOr<std::optional<std::string>> value = (*store)->Get(Table::kJobs, "job 1");
  ASSERT_TRUE(value.ok()) << value.status();
  EXPECT_EQ(*value, "queued");
}

// The compression RocksDB's newest OPTIONS file records for each family.
std::map<std::string, std::string> FamilyCompression(const fs::path& db) {
  fs::path newest;
  for (const auto& entry : fs::directory_iterator(db)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("OPTIONS-", 0) == 0 && (newest.empty() || name > newest.filename().string())) {
      newest = entry.path();
    }
  }
  std::map<std::string, std::string> compression;
  std::ifstream in(newest);
  std::string line, family;
  while (std::getline(in, line)) {
    if (line.rfind("[CFOptions \"", 0) == 0) family = line.substr(12, line.find('"', 12) - 12);
    const size_t at = line.find("compression=");
    if (!family.empty() && at != std::string::npos && line.find_first_not_of(' ') == at) {
      compression[family] = line.substr(at + 12);
    }
  }
  return compression;
}

// Raw pixels gain nothing from Snappy, which cost CPU at every flush; the small records keep it.
TEST(RocksStore, FramesAreStoredUncompressed) {
  TempDir dir;
  {
    absl::StatusOr<std::unique_ptr<Store>> store = OpenRocksStore(dir.path() / "db", SmallOptions());
    ASSERT_TRUE(store.ok()) << store.status();
  }
  const std::map<std::string, std::string> compression = FamilyCompression(dir.path() / "db");
  EXPECT_EQ(compression.at(std::string(TableName(Table::kFrames))), "kNoCompression");
  EXPECT_EQ(compression.at(std::string(TableName(Table::kJobs))), "kSnappyCompression");
  EXPECT_EQ(compression.at(std::string(TableName(Table::kObjects))), "kSnappyCompression");
}

TEST(RocksStore, DataPersistsAcrossReopen) {
  TempDir dir;
  const std::string path = (dir.path() / "nested" / "db").string();
  {
    absl::StatusOr<std::unique_ptr<Store>> store = OpenRocksStore(path, SmallOptions());
    ASSERT_TRUE(store.ok()) << store.status();
    WriteBatch batch;
    batch.Put(Table::kStreams, "s", "stream");
    batch.Put(Table::kFrames, "f", std::string(100000, 'x'));
    ASSERT_TRUE((*store)->Write(batch).ok());
    WriteBatch unsynced;  // not synced, but the store is closed cleanly
    unsynced.Put(Table::kJobs, "j", "job");
    ASSERT_TRUE((*store)->Write(unsynced, WriteOptions{.sync = false}).ok());
  }
  absl::StatusOr<std::unique_ptr<Store>> store = OpenRocksStore(path, SmallOptions());
  ASSERT_TRUE(store.ok()) << store.status();
  EXPECT_EQ(*(*store)->Get(Table::kStreams, "s"), "stream");
  EXPECT_EQ(*(*store)->Get(Table::kFrames, "f"), std::string(100000, 'x'));
  EXPECT_EQ(*(*store)->Get(Table::kJobs, "j"), "job");
  // After a flush the data lives in table files, and still reads back after reopening.
  ASSERT_TRUE((*store)->Flush().ok());
  store->reset();
  store = OpenRocksStore(path, SmallOptions());
  ASSERT_TRUE(store.ok()) << store.status();
  EXPECT_EQ(*(*store)->Get(Table::kFrames, "f"), std::string(100000, 'x'));
}

TEST(RocksStore, ReadOnlyReadsAndRefusesWrites) {
  TempDir dir;
  const std::string path = (dir.path() / "db").string();
  absl::StatusOr<std::unique_ptr<Store>> writer = OpenRocksStore(path, SmallOptions());
  ASSERT_TRUE(writer.ok()) << writer.status();
  WriteBatch batch;
  batch.Put(Table::kObjects, "o1", "object");
  ASSERT_TRUE((*writer)->Write(batch).ok());
  ASSERT_TRUE((*writer)->Flush().ok());

  // While the writer holds the lock: read-only takes none.
  RocksStoreOptions read_only = SmallOptions();
  read_only.read_only = true;
  absl::StatusOr<std::unique_ptr<Store>> reader = OpenRocksStore(path, read_only);
  ASSERT_TRUE(reader.ok()) << reader.status();
  EXPECT_EQ(*(*reader)->Get(Table::kObjects, "o1"), "object");
  int scanned = 0;
  ASSERT_TRUE((*reader)
                  ->Scan(Table::kObjects, "", "",
                         [&](std::string_view, std::string_view) { return ++scanned, true; })
                  .ok());
  EXPECT_EQ(scanned, 1);
  absl::Status write = (*reader)->Write(batch);
  EXPECT_EQ(write.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(write.message()), HasSubstr("read-only"));
  EXPECT_THAT(std::string(write.message()), HasSubstr(path));
  EXPECT_TRUE((*reader)->Flush().ok());
}

TEST(RocksStore, SecondWritableOpenInThisProcessIsUnavailable) {
  TempDir dir;
  const std::string path = (dir.path() / "db").string();
  absl::StatusOr<std::unique_ptr<Store>> first = OpenRocksStore(path, SmallOptions());
  ASSERT_TRUE(first.ok()) << first.status();
  absl::StatusOr<std::unique_ptr<Store>> second = OpenRocksStore(path, SmallOptions());
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), absl::StatusCode::kUnavailable) << second.status();
  EXPECT_THAT(std::string(second.status().message()), HasSubstr(path));
  EXPECT_THAT(std::string(second.status().message()), HasSubstr("coordinator running"));
}

// Another process (here a forked child that takes the same fcntl lock RocksDB takes on LOCK,
// as a running coordinator would) holds the database.
TEST(RocksStore, OpenLockedByAnotherProcessIsUnavailable) {
  TempDir dir;
  const std::string path = (dir.path() / "db").string();
  ASSERT_TRUE(OpenRocksStore(path, SmallOptions()).ok());  // create, then close
  const std::string lock_file = path + "/LOCK";
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Only async-signal-safe calls in the child.
    const int fd = open(lock_file.c_str(), O_RDWR);
    struct flock lock = {};
    lock.l_type = F_WRLCK;
    lock.l_whence = SEEK_SET;
    const char ok = (fd >= 0 && fcntl(fd, F_SETLK, &lock) == 0) ? 1 : 0;
    (void)!write(ready[1], &ok, 1);
    pause();  // until killed
    _exit(0);
  }
  char ok = 0;
  ASSERT_EQ(read(ready[0], &ok, 1), 1);
  close(ready[0]);
  close(ready[1]);
  absl::StatusOr<std::unique_ptr<Store>> store = OpenRocksStore(path, SmallOptions());
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  ASSERT_EQ(ok, 1) << "the child could not lock " << lock_file;
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kUnavailable) << store.status();
  EXPECT_THAT(std::string(store.status().message()), HasSubstr(path));
  EXPECT_THAT(std::string(store.status().message()), HasSubstr("coordinator running"));
  // The lock went with the child.
  EXPECT_TRUE(OpenRocksStore(path, SmallOptions()).ok());
}

TEST(RocksStore, MissingDirectoryIsNotFoundWithoutCreate) {
  TempDir dir;
  const std::string path = (dir.path() / "absent").string();
  RocksStoreOptions options = SmallOptions();
  options.create_if_missing = false;
  absl::StatusOr<std::unique_ptr<Store>> store = OpenRocksStore(path, options);
  EXPECT_EQ(store.status().code(), absl::StatusCode::kNotFound) << store.status();
  EXPECT_THAT(std::string(store.status().message()), HasSubstr(path));
  EXPECT_FALSE(fs::exists(path));

  RocksStoreOptions read_only = SmallOptions();
  read_only.read_only = true;  // never creates, even with create_if_missing
  store = OpenRocksStore(path, read_only);
  EXPECT_EQ(store.status().code(), absl::StatusCode::kNotFound) << store.status();
  EXPECT_FALSE(fs::exists(path));

  // A directory that exists but holds no database.
  fs::create_directories(path);
  store = OpenRocksStore(path, options);
  EXPECT_EQ(store.status().code(), absl::StatusCode::kNotFound) << store.status();
  EXPECT_THAT(std::string(store.status().message()), HasSubstr("no database"));
}

TEST(RocksStore, CorruptManifestIsDataLoss) {
  TempDir dir;
  const std::string path = (dir.path() / "db").string();
  ASSERT_TRUE(OpenRocksStore(path, SmallOptions()).ok());
  std::string current;
  std::getline(std::ifstream(path + "/CURRENT"), current);
  ASSERT_FALSE(current.empty());
  std::ofstream(path + "/" + current, std::ios::binary | std::ios::trunc)
      << std::string(64, '\x5A');
  absl::StatusOr<std::unique_ptr<Store>> store = OpenRocksStore(path, SmallOptions());
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kDataLoss) << store.status();
  EXPECT_THAT(std::string(store.status().message()), HasSubstr(path));
}

}  // namespace
}  // namespace lrod::storage
