#pragma once
// How the coordinator lays its records out in the Store (DESIGN.md §4): the key of each kind of
// record, reading and parsing values, and the conversions between stored records and the
// in-memory types. Keys are big-endian tuples (storage/keys.h), so scans follow stream,
// sequence and frame order.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "discovery/global_step.h"
#include "discovery/motion_filter.h"
#include "proto/lrod.pb.h"
#include "storage/keys.h"
#include "storage/store.h"

namespace lrod::coordinator {

namespace keys {
inline std::string Meta() { return "meta"; }
inline std::string Stream(std::string_view name) { return storage::KeyBuilder().Str(name).Build(); }
inline std::string SequencePrefix(std::string_view stream) { return Stream(stream); }
inline std::string Sequence(std::string_view stream, uint64_t sequence) {
  return storage::KeyBuilder().Str(stream).U64(sequence).Build();
}
inline std::string FramePrefix(std::string_view stream, uint64_t sequence) { return Sequence(stream, sequence); }
inline std::string Frame(std::string_view stream, uint64_t sequence, uint64_t index) {
  return storage::KeyBuilder().Str(stream).U64(sequence).U64(index).Build();
}
inline std::string Job(uint64_t job) { return storage::KeyBuilder().U64(job).Build(); }
inline std::string JobPrefix(uint64_t job) { return Job(job); }
inline std::string Task(uint64_t job, uint64_t task) { return storage::KeyBuilder().U64(job).U64(task).Build(); }
inline std::string PartialModel(uint64_t job, uint64_t partial_model) {
  return storage::KeyBuilder().U64(job).U64(partial_model).Build();
}
inline std::string Object(uint64_t object) { return storage::KeyBuilder().U64(object).Build(); }
inline std::string Sighting(std::string_view stream, double first_seen, uint64_t object) {
  return storage::KeyBuilder().Str(stream).F64(first_seen).U64(object).Build();
}
}  // namespace keys

// A stored value that does not parse is DATA_LOSS naming the table and key.
template <class Message>
absl::StatusOr<Message> ParseRecord(std::string_view bytes, std::string_view table, std::string_view key) {
  Message m;
  if (!m.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return absl::DataLossError(absl::StrCat("corrupt record in table ", std::string(table), " (key of ",
                                            key.size(), " bytes)"));
  }
  return m;
}

template <class Message>
absl::StatusOr<std::optional<Message>> ReadRecord(const storage::Store& store, storage::Table table,
                                                  const std::string& key) {
  absl::StatusOr<std::optional<std::string>> value = store.Get(table, key);
  if (!value.ok()) return value.status();
  if (!value->has_value()) return std::optional<Message>();
  absl::StatusOr<Message> parsed = ParseRecord<Message>(**value, storage::TableName(table), key);
  if (!parsed.ok()) return parsed.status();
  return std::optional<Message>(std::move(*parsed));
}

void ToProto(const discovery::MotionSequencer::State& state, v1::SequencerState* out);
discovery::MotionSequencer::State FromProto(const v1::SequencerState& state);

// The stored form of an object of the global step: summary (centroid, size, mean colour,
// counts, streams), one sighting per stream and sequence it was seen in, member ids.
v1::ObjectRecord ToObjectRecord(const discovery::ObjectModel& object, uint64_t object_id, uint64_t job_id,
                                const std::map<uint64_t, const discovery::PartialModel*>& partial_by_id,
                                const std::map<uint64_t, std::string>& stream_of_partial);
// Sets the object id everywhere the record carries it (the record and its summary), for a
// record built before its id was allocated.
void AssignObjectId(uint64_t object_id, v1::ObjectRecord& record);

}  // namespace lrod::coordinator
