#include "storage/keys.h"

#include <bit>
#include <cstring>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace lrod::storage {
namespace {

constexpr char kEscape = '\x00';
constexpr char kEscapedZero = '\xFF';
constexpr char kTerminator = '\x01';
constexpr uint64_t kSignBit = uint64_t{1} << 63;

void AppendBigEndian(uint64_t value, std::string& out) {
  for (int shift = 56; shift >= 0; shift -= 8) {
    out.push_back(static_cast<char>((value >> shift) & 0xFF));
  }
}

}  // namespace

KeyBuilder& KeyBuilder::U64(uint64_t value) {
  AppendBigEndian(value, key_);
  return *this;
}

KeyBuilder& KeyBuilder::Str(std::string_view value) {
  key_.reserve(key_.size() + value.size() + 2);
  for (char c : value) {
    key_.push_back(c);
    if (c == kEscape) key_.push_back(kEscapedZero);
  }
  key_.push_back(kEscape);
  key_.push_back(kTerminator);
  return *this;
}

KeyBuilder& KeyBuilder::F64(double value) {
  uint64_t bits = std::bit_cast<uint64_t>(value);
  // Positives above negatives; negatives in reverse magnitude order.
  bits = (bits & kSignBit) ? ~bits : (bits | kSignBit);
  AppendBigEndian(bits, key_);
  return *this;
}

absl::StatusOr<uint64_t> KeyReader::U64() {
  if (key_.size() - position_ < 8) {
    return absl::InvalidArgumentError(absl::StrCat("truncated key: a 64-bit number needs 8 bytes at offset ",
                                                   position_, ", ", key_.size() - position_, " left"));
  }
  uint64_t value = 0;
  for (int i = 0; i < 8; ++i) {
    value = (value << 8) | static_cast<uint8_t>(key_[position_ + i]);
  }
  position_ += 8;
  return value;
}

absl::StatusOr<std::string> KeyReader::Str() {
  std::string value;
  size_t i = position_;
  while (i < key_.size()) {
    const char c = key_[i];
    if (c != kEscape) {
      value.push_back(c);
      ++i;
      continue;
    }
    if (i + 1 >= key_.size()) break;  // an escape with nothing after it: truncated
    const char next = key_[i + 1];
    if (next == kTerminator) {
      position_ = i + 2;
      return value;
    }
    if (next != kEscapedZero) {
      return absl::InvalidArgumentError(
          absl::StrCat("malformed string in key: byte 0x00 followed by 0x",
                       absl::Hex(static_cast<uint8_t>(next), absl::kZeroPad2), " at offset ", i));
    }
    value.push_back('\0');
    i += 2;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("truncated key: the string at offset ", position_, " has no terminator"));
}

absl::StatusOr<double> KeyReader::F64() {
  absl::StatusOr<uint64_t> bits = U64();
  if (!bits.ok()) return bits.status();
  const uint64_t raw = (*bits & kSignBit) ? (*bits & ~kSignBit) : ~*bits;
  return std::bit_cast<double>(raw);
}

std::string PrefixEnd(std::string_view prefix) {
  std::string end(prefix);
  while (!end.empty() && static_cast<uint8_t>(end.back()) == 0xFF) end.pop_back();
  if (!end.empty()) end.back() = static_cast<char>(static_cast<uint8_t>(end.back()) + 1);
  return end;
}

}  // namespace lrod::storage
