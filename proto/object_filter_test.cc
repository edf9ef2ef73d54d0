// ObjectFilter semantics (proto/lrod.proto, ListObjects): validation messages and every
// condition at its boundary.

#include "proto/object_filter.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace lrod::wire {
namespace {

// An object 0.30 m at its longest side, centred at (1, 2, 0.5), seen from 10 s to 20 s,
// mean colour (200, 40, 40), from job 7 over streams "kitchen" and "office".
v1::ObjectSummary Mug() {
  v1::ObjectSummary o;
  o.set_object_id(3);
  o.set_job_id(7);
  for (double c : {1.0, 2.0, 0.5}) o.add_centroid(c);
  for (double s : {0.10, 0.30, 0.20}) o.add_size(s);
  for (uint32_t c : {200u, 40u, 40u}) o.add_color(c);
  o.set_first_seen(10.0);
  o.set_last_seen(20.0);
  o.add_streams("kitchen");
  o.add_streams("office");
  return o;
}

void SetBox(v1::ObjectFilter& f, std::initializer_list<double> lo, std::initializer_list<double> hi) {
  f.clear_box_min();
  f.clear_box_max();
  for (double v : lo) f.add_box_min(v);
  for (double v : hi) f.add_box_max(v);
}

std::string Message(const absl::Status& s) { return std::string(s.message()); }

TEST(ObjectFilter, EmptyFilterIsValidAndMatchesEverything) {
  const v1::ObjectFilter f;
  EXPECT_TRUE(ValidateObjectFilter(f).ok());
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  EXPECT_TRUE(ObjectMatches(v1::ObjectSummary(), f));
}

TEST(ObjectFilter, StreamMustBeOneOfTheObjectsStreams) {
  v1::ObjectFilter f;
  f.set_stream("office");
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  f.set_stream("garage");
  EXPECT_FALSE(ObjectMatches(Mug(), f));
  f.set_stream("kitche");  // no prefix matching
  EXPECT_FALSE(ObjectMatches(Mug(), f));
}

TEST(ObjectFilter, JobIdZeroMeansAny) {
  v1::ObjectFilter f;
  f.set_job_id(7);
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  f.set_job_id(8);
  EXPECT_FALSE(ObjectMatches(Mug(), f));
}

TEST(ObjectFilter, SeenAfterComparesLastSeenInclusive) {
  v1::ObjectFilter f;
  f.set_seen_after(20.0);
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  f.set_seen_after(std::nextafter(20.0, 30.0));
  EXPECT_FALSE(ObjectMatches(Mug(), f));
  f.set_seen_after(0.0);  // set to 0 is still a condition, and passes
  EXPECT_TRUE(ObjectMatches(Mug(), f));
}

TEST(ObjectFilter, SeenBeforeComparesFirstSeenInclusive) {
  v1::ObjectFilter f;
  f.set_seen_before(10.0);
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  f.set_seen_before(9.999);
  EXPECT_FALSE(ObjectMatches(Mug(), f));
}

TEST(ObjectFilter, ATimeWindowInsideTheObjectsSpanMatches) {
  // Seen from 10 to 20 s: still seen after 15 and already seen before 12.
  v1::ObjectFilter f;
  f.set_seen_after(15.0);
  f.set_seen_before(12.0);
  EXPECT_TRUE(ValidateObjectFilter(f).ok());
  EXPECT_TRUE(ObjectMatches(Mug(), f));
}

TEST(ObjectFilter, SizesCompareTheLongestSideInclusive) {
  v1::ObjectFilter f;
  f.set_min_size(0.30);
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  f.set_min_size(0.31);
  EXPECT_FALSE(ObjectMatches(Mug(), f));
  f.clear_min_size();
  f.set_max_size(0.30);
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  f.set_max_size(0.25);  // the 0.20 and 0.10 sides fit, the longest does not
  EXPECT_FALSE(ObjectMatches(Mug(), f));
}

TEST(ObjectFilter, ColourWithinTheToleranceInclusive) {
  v1::ObjectFilter f;
  // (236, 88, 40) is at distance sqrt(36^2 + 48^2) = 60 from (200, 40, 40): the default.
  for (uint32_t c : {236u, 88u, 40u}) f.add_color(c);
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  f.set_color_tolerance(59.99);
  EXPECT_FALSE(ObjectMatches(Mug(), f));
  f.set_color_tolerance(60.0);
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  // (237, 88, 40): distance sqrt(37^2 + 48^2) = 60.6, beyond the default.
  f.set_color(0, 237);
  f.set_color_tolerance(0);
  EXPECT_FALSE(ObjectMatches(Mug(), f));
  f.set_color_tolerance(61);
  EXPECT_TRUE(ObjectMatches(Mug(), f));
}

TEST(ObjectFilter, ObjectWithoutColourNeverMatchesAColour) {
  v1::ObjectFilter f;
  for (uint32_t c : {0u, 0u, 0u}) f.add_color(c);
  f.set_color_tolerance(1000);
  v1::ObjectSummary o = Mug();
  o.clear_color();
  EXPECT_FALSE(ObjectMatches(o, f));
}

TEST(ObjectFilter, CentroidInsideTheClosedBox) {
  v1::ObjectFilter f;
  SetBox(f, {1.0, 2.0, 0.5}, {1.0, 2.0, 0.5});  // a degenerate box on the centroid
  EXPECT_TRUE(ValidateObjectFilter(f).ok());
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  SetBox(f, {0, 0, 0}, {2, 2, 1});
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  SetBox(f, {0, 0, 0}, {2, 1.999, 1});  // y just outside
  EXPECT_FALSE(ObjectMatches(Mug(), f));
  SetBox(f, {1.001, 0, 0}, {2, 3, 1});  // x just outside
  EXPECT_FALSE(ObjectMatches(Mug(), f));
  v1::ObjectSummary no_centroid = Mug();
  no_centroid.clear_centroid();
  SetBox(f, {-1e9, -1e9, -1e9}, {1e9, 1e9, 1e9});
  EXPECT_FALSE(ObjectMatches(no_centroid, f));
}

TEST(ObjectFilter, EveryConditionMustHold) {
  v1::ObjectFilter f;
  f.set_stream("kitchen");
  f.set_job_id(7);
  f.set_min_size(0.2);
  SetBox(f, {0, 0, 0}, {2, 3, 1});
  EXPECT_TRUE(ObjectMatches(Mug(), f));
  f.set_max_size(0.29);
  EXPECT_FALSE(ObjectMatches(Mug(), f));
}

TEST(ObjectFilterValidate, BoxNeedsBothCornersOfThreeNumbersInOrder) {
  v1::ObjectFilter f;
  SetBox(f, {0, 0, 0}, {});
  EXPECT_EQ(Message(ValidateObjectFilter(f)),
            "filter.box_min is set without filter.box_max: a box needs both corners");
  SetBox(f, {0, 0}, {1, 1, 1});
  EXPECT_EQ(Message(ValidateObjectFilter(f)), "filter.box_min must have 3 numbers (x, y, z), got 2");
  SetBox(f, {0, 0, 0}, {1, 1, 1, 1});
  EXPECT_EQ(Message(ValidateObjectFilter(f)), "filter.box_max must have 3 numbers (x, y, z), got 4");
  SetBox(f, {0, 2, 0}, {1, 1, 1});
  EXPECT_EQ(Message(ValidateObjectFilter(f)),
            "filter.box_min[1] (2) is larger than filter.box_max[1] (1)");
  SetBox(f, {0, 0, std::nan("")}, {1, 1, 1});
  EXPECT_EQ(ValidateObjectFilter(f).code(), absl::StatusCode::kInvalidArgument);
}

TEST(ObjectFilterValidate, ColourHasThreeNumbersUpTo255) {
  v1::ObjectFilter f;
  f.add_color(1);
  f.add_color(2);
  EXPECT_EQ(Message(ValidateObjectFilter(f)), "filter.color must have 3 numbers (R, G, B), got 2");
  f.add_color(256);
  EXPECT_EQ(Message(ValidateObjectFilter(f)), "filter.color[2] must be 0-255, got 256");
  f.set_color(2, 255);
  EXPECT_TRUE(ValidateObjectFilter(f).ok());
  f.set_color_tolerance(-1);
  EXPECT_EQ(Message(ValidateObjectFilter(f)),
            "filter.color_tolerance must be a finite number >= 0, got -1");
  f.clear_color();
  f.set_color_tolerance(10);
  EXPECT_EQ(Message(ValidateObjectFilter(f)), "filter.color_tolerance is set but filter.color is not");
}

TEST(ObjectFilterValidate, SizesAreNonNegativeAndOrdered) {
  v1::ObjectFilter f;
  f.set_min_size(-0.1);
  EXPECT_EQ(Message(ValidateObjectFilter(f)), "filter.min_size must be a finite number >= 0, got -0.1");
  f.set_min_size(0.5);
  f.set_max_size(0.4);
  EXPECT_EQ(Message(ValidateObjectFilter(f)),
            "filter.min_size (0.5) is larger than filter.max_size (0.4)");
  f.set_max_size(0.5);
  EXPECT_TRUE(ValidateObjectFilter(f).ok());
  f.set_max_size(std::numeric_limits<double>::infinity());
  EXPECT_EQ(ValidateObjectFilter(f).code(), absl::StatusCode::kInvalidArgument);
}

TEST(ObjectFilterValidate, TimesAreFinite) {
  v1::ObjectFilter f;
  f.set_seen_after(std::nan(""));
  EXPECT_EQ(Message(ValidateObjectFilter(f)), "filter.seen_after must be a finite number");
  f.clear_seen_after();
  f.set_seen_before(-std::numeric_limits<double>::infinity());
  EXPECT_EQ(Message(ValidateObjectFilter(f)), "filter.seen_before must be a finite number");
}

}  // namespace
}  // namespace lrod::wire
