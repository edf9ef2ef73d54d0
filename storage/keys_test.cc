#include "storage/keys.h"

#include <bit>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

namespace lrod::storage {
namespace {

using namespace std::string_literals;

TEST(KeyBuilder, U64IsEightBytesBigEndian) {
  EXPECT_EQ(KeyBuilder().U64(0x0102030405060708ull).key(), "\x01\x02\x03\x04\x05\x06\x07\x08"s);
  EXPECT_EQ(KeyBuilder().U64(0).key(), std::string(8, '\0'));
}

TEST(KeyBuilder, StrEscapesZerosAndTerminates) {
  EXPECT_EQ(KeyBuilder().Str("ab").key(), "ab\x00\x01"s);
  EXPECT_EQ(KeyBuilder().Str("a\0b"s).key(), "a\x00\xFF" "b\x00\x01"s);
  EXPECT_EQ(KeyBuilder().Str("").key(), "\x00\x01"s);
}

TEST(KeyBuilder, StrOrderKeepsPrefixesFirst) {
  const std::string a = KeyBuilder().Str("a").Build();
  const std::string a_zero = KeyBuilder().Str("a\0"s).Build();
  const std::string ab = KeyBuilder().Str("ab").Build();
  EXPECT_LT(a, a_zero);
  EXPECT_LT(a_zero, ab);
  // A following part never makes a shorter string sort after a longer one.
  EXPECT_LT(KeyBuilder().Str("a").U64(~0ull).Build(), KeyBuilder().Str("a\0"s).U64(0).Build());
  EXPECT_LT(KeyBuilder().Str("a").U64(~0ull).Build(), ab);
}

TEST(KeyBuilder, F64OrdersSignsAndZeros) {
  const std::vector<double> ascending = {-std::numeric_limits<double>::infinity(),
                                         -1e300, -1.0, -std::numeric_limits<double>::denorm_min(),
                                         -0.0, 0.0, std::numeric_limits<double>::denorm_min(),
                                         1.0, 1e300, std::numeric_limits<double>::infinity()};
  for (size_t i = 1; i < ascending.size(); ++i) {
    EXPECT_LT(KeyBuilder().F64(ascending[i - 1]).key(), KeyBuilder().F64(ascending[i]).key())
        << ascending[i - 1] << " vs " << ascending[i];
  }
  // +0 is the sign bit flipped: 0x80 then zeros.
  EXPECT_EQ(KeyBuilder().F64(0.0).key(), "\x80"s + std::string(7, '\0'));
}

TEST(KeyReader, RoundTripsEveryPart) {
  const std::string text = "str\0with\0\0zeros\xFF\x01"s;
  const std::string key =
      KeyBuilder().U64(42).Str(text).F64(-2.5).Str("").U64(~0ull).F64(-0.0).Build();
  KeyReader reader(key);
  EXPECT_EQ(reader.U64().value(), 42u);
  EXPECT_EQ(reader.Str().value(), text);
  EXPECT_EQ(reader.F64().value(), -2.5);
  EXPECT_EQ(reader.Str().value(), "");
  EXPECT_EQ(reader.U64().value(), ~0ull);
  const double negative_zero = reader.F64().value();
  EXPECT_EQ(negative_zero, 0.0);
  EXPECT_TRUE(std::signbit(negative_zero));
  EXPECT_TRUE(reader.done());
}

TEST(KeyReader, RoundTripsNanBits) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::string key = KeyBuilder().F64(nan).F64(-nan).Build();
  KeyReader reader(key);
  const double a = reader.F64().value();
  const double b = reader.F64().value();
  EXPECT_EQ(std::bit_cast<uint64_t>(a), std::bit_cast<uint64_t>(nan));
  EXPECT_EQ(std::bit_cast<uint64_t>(b), std::bit_cast<uint64_t>(-nan));
}

TEST(KeyReader, TruncatedNumberIsInvalidArgument) {
  const std::string key = "\x01\x02\x03"s;
  KeyReader reader(key);
  absl::StatusOr<uint64_t> value = reader.U64();
  ASSERT_FALSE(value.ok());
  EXPECT_EQ(value.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(value.status().message()).find("truncated key"), std::string::npos)
      << value.status();
  EXPECT_EQ(reader.rest().size(), 3u);  // nothing consumed
}

TEST(KeyReader, UnterminatedStringIsTruncated) {
  for (const std::string& key : {"abc"s, "abc\x00"s, "a\x00\xFF"s}) {
    KeyReader reader(key);
    absl::StatusOr<std::string> value = reader.Str();
    ASSERT_FALSE(value.ok()) << key.size();
    EXPECT_EQ(value.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(std::string(value.status().message()).find("truncated key"), std::string::npos)
        << value.status();
  }
}

TEST(KeyReader, BadEscapeIsMalformed) {
  const std::string key = "a\x00\x02"s;
  KeyReader reader(key);
  absl::StatusOr<std::string> value = reader.Str();
  ASSERT_FALSE(value.ok());
  EXPECT_EQ(value.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(value.status().message()).find("malformed string in key"),
            std::string::npos)
      << value.status();
}

// Random tuples (number, string with zeros, double, number): the byte order of their keys is
// the order of the tuples.
TEST(KeyBuilder, ByteOrderIsTupleOrder) {
  std::mt19937_64 rng(7);
  auto random_string = [&] {
    const size_t length = rng() % 4;
    std::string s;
    for (size_t i = 0; i < length; ++i) {
      // Few distinct bytes, zeros and 0xFF among them, so equal prefixes are common.
      static constexpr char kBytes[] = {'\0', '\x01', 'a', 'b', '\xFF'};
      s.push_back(kBytes[rng() % 5]);
    }
    return s;
  };
  auto random_double = [&] {
    static constexpr double kValues[] = {-1e9, -3.5, -1e-300, -0.0, 0.0, 1e-300, 2.0, 7e12};
    return rng() % 3 == 0 ? kValues[rng() % 8]
                          : std::uniform_real_distribution<double>(-1e3, 1e3)(rng);
  };
  using Tuple = std::tuple<uint64_t, std::string, double, uint64_t>;
  std::vector<Tuple> tuples;
  for (int i = 0; i < 400; ++i) {
    tuples.emplace_back(rng() % 3 == 0 ? rng() : rng() % 4, random_string(), random_double(),
                        rng() % 3);
  }
  auto key_of = [](const Tuple& t) {
    return KeyBuilder().U64(std::get<0>(t)).Str(std::get<1>(t)).F64(std::get<2>(t))
        .U64(std::get<3>(t)).Build();
  };
  // -0.0 == 0.0 as doubles but their keys differ (-0 first); compare doubles by key order.
  auto tuple_less = [](const Tuple& a, const Tuple& b) {
    const auto da = std::get<2>(a), db = std::get<2>(b);
    const bool double_less = da < db || (da == db && std::signbit(da) && !std::signbit(db));
    const bool double_equal = da == db && std::signbit(da) == std::signbit(db);
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) < std::get<0>(b);
    if (std::get<1>(a) != std::get<1>(b)) return std::get<1>(a) < std::get<1>(b);
    if (!double_equal) return double_less;
    return std::get<3>(a) < std::get<3>(b);
  };
  for (size_t i = 0; i < tuples.size(); ++i) {
    for (size_t j = 0; j < tuples.size(); ++j) {
      const std::string ki = key_of(tuples[i]), kj = key_of(tuples[j]);
      ASSERT_EQ(ki < kj, tuple_less(tuples[i], tuples[j])) << i << " vs " << j;
    }
    const std::string key = key_of(tuples[i]);
    KeyReader reader(key);
    EXPECT_EQ(reader.U64().value(), std::get<0>(tuples[i]));
    EXPECT_EQ(reader.Str().value(), std::get<1>(tuples[i]));
    EXPECT_EQ(std::bit_cast<uint64_t>(reader.F64().value()),
              std::bit_cast<uint64_t>(std::get<2>(tuples[i])));
    EXPECT_EQ(reader.U64().value(), std::get<3>(tuples[i]));
    EXPECT_TRUE(reader.done());
  }
}

TEST(PrefixEnd, IsTheSmallestKeyAfterThePrefix) {
  EXPECT_EQ(PrefixEnd("ab"), "ac");
  EXPECT_EQ(PrefixEnd("a\xFF\xFF"s), "b");
  EXPECT_EQ(PrefixEnd("\xFF\xFF"s), "");
  EXPECT_EQ(PrefixEnd(""), "");
  const std::string prefix = KeyBuilder().Str("stream").Build();
  EXPECT_LT(KeyBuilder().Str("stream").U64(~0ull).Build(), PrefixEnd(prefix));
  EXPECT_GT(KeyBuilder().Str("stream\0"s).Build(), PrefixEnd(prefix));
}

}  // namespace
}  // namespace lrod::storage
