#pragma once
// Order-preserving keys (DESIGN.md §4): a tuple of numbers and strings encoded so that the byte
// order of the keys (what RocksDB and the memory store compare) is the order of the tuples.
// Scans over a table therefore follow stream, sequence and time.
//
//   U64: 8 bytes big-endian.
//   Str: the bytes with 0x00 escaped as 0x00 0xFF, terminated by 0x00 0x01, so "a" < "a\0" <
//        "ab" and no string's encoding is a prefix of another's.
//   F64: the IEEE bits big-endian, sign bit flipped for positives and every bit flipped for
//        negatives: -inf < -1 < -0 < +0 < 1 < +inf (NaNs sort beyond the infinities).

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace lrod::storage {

class KeyBuilder {
 public:
  KeyBuilder& U64(uint64_t value);
  KeyBuilder& Str(std::string_view value);
  KeyBuilder& F64(double value);

  const std::string& key() const { return key_; }
  std::string Build() && { return std::move(key_); }
  std::string Build() const& { return key_; }

 private:
  std::string key_;
};

// Reads the parts of a key in the order they were built. Errors are INVALID_ARGUMENT: "truncated
// key" when a part runs past the end, "malformed string in key" for a bad escape.
class KeyReader {
 public:
  // Reads `key` in place: it must outlive the reader.
  explicit KeyReader(std::string_view key) : key_(key) {}
  explicit KeyReader(const char* key) : key_(key) {}
  explicit KeyReader(std::string&& key) = delete;  // would dangle

  absl::StatusOr<uint64_t> U64();
  absl::StatusOr<std::string> Str();
  absl::StatusOr<double> F64();

  // Every byte has been read.
  bool done() const { return position_ == key_.size(); }
  // The bytes not read yet.
  std::string_view rest() const { return key_.substr(position_); }

 private:
  std::string_view key_;
  size_t position_ = 0;
};

// The smallest key greater than every key that starts with `prefix`, the exclusive end of a
// prefix scan; empty (no upper bound) when there is none (empty prefix, or only 0xFF bytes).
std::string PrefixEnd(std::string_view prefix);

}  // namespace lrod::storage
