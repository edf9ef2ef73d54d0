# The coordinator's persistent state (store.h): the Store interface, order-preserving keys, an
# in-memory implementation for tests and the RocksDB one. RocksDB is linked privately: nothing
# outside rocks_store.cc sees its headers.
lrod_library(lrod_storage
  SOURCES store.cc keys.cc memory_store.cc rocks_store.cc
  DEPS absl::status absl::statusor absl::strings)
target_link_libraries(lrod_storage PRIVATE RocksDB::rocksdb)

lrod_test(storage_keys_test SOURCES keys_test.cc LABEL unit DEPS lrod_storage)
lrod_test(storage_store_test SOURCES store_test.cc LABEL unit DEPS lrod_storage)
