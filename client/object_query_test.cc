// The objects' shared form: results-folder records as ObjectSummary, their JSON, and the
// --color / --box parsers.

#include "client/object_query.h"

#include <gtest/gtest.h>

#include "proto/object_filter.h"

namespace lrod::client {
namespace {

results::ObjectRecord Record() {
  results::ObjectRecord o;
  o.id = 4;
  o.candidate_ids = {10, 11, 12};
  o.partial_models = 2;
  o.centroid = {0.5, -1.0, 0.75};
  o.size = {0.1, 0.2, 0.05};
  o.first_seen = 3.5;
  o.last_seen = 9.0;
  o.cloud.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  o.cloud.colors = {{{10, 200, 0}}, {{11, 201, 0}}, {{11, 201, 255}}};
  return o;
}

TEST(ToObjectSummary, CarriesEveryFieldAndTheRoundedMeanColour) {
  const v1::ObjectSummary s = ToObjectSummary(Record());
  EXPECT_EQ(s.object_id(), 4u);
  ASSERT_EQ(s.centroid_size(), 3);
  EXPECT_EQ(s.centroid(0), 0.5);
  EXPECT_EQ(s.centroid(1), -1.0);
  EXPECT_EQ(s.centroid(2), 0.75);
  ASSERT_EQ(s.size_size(), 3);
  EXPECT_EQ(s.size(1), 0.2);
  EXPECT_EQ(s.candidates(), 3u);
  EXPECT_EQ(s.partial_models(), 2u);
  EXPECT_EQ(s.first_seen(), 3.5);
  EXPECT_EQ(s.last_seen(), 9.0);
  EXPECT_EQ(s.points(), 3u);
  // (10 + 11 + 11) / 3 = 10.67 -> 11; (200 + 201 + 201) / 3 = 200.67 -> 201; 255 / 3 = 85.
  ASSERT_EQ(s.color_size(), 3);
  EXPECT_EQ(s.color(0), 11u);
  EXPECT_EQ(s.color(1), 201u);
  EXPECT_EQ(s.color(2), 85u);
  EXPECT_EQ(s.job_id(), 0u);
  EXPECT_EQ(s.streams_size(), 0);
}

TEST(ToObjectSummary, NoCloudMeansNoColour) {
  results::ObjectRecord o = Record();
  o.cloud = {};
  const v1::ObjectSummary s = ToObjectSummary(o);
  EXPECT_EQ(s.color_size(), 0);
  EXPECT_EQ(s.points(), 0u);
}

TEST(ToObjectSummary, FiltersApplyToResultsFolderObjects) {
  const v1::ObjectSummary s = ToObjectSummary(Record());
  v1::ObjectFilter f;
  f.set_max_size(0.2);  // longest side 0.2
  EXPECT_TRUE(wire::ObjectMatches(s, f));
  f.set_max_size(0.19);
  EXPECT_FALSE(wire::ObjectMatches(s, f));
}

TEST(ObjectSummaryJson, TheListFieldsAndKnownExtras) {
  v1::ObjectSummary s = ToObjectSummary(Record());
  nlohmann::json j = ObjectSummaryJson(s);
  EXPECT_EQ(j["id"], 4);
  EXPECT_EQ(j["centroid"], nlohmann::json({0.5, -1.0, 0.75}));
  EXPECT_EQ(j["size"], nlohmann::json({0.1, 0.2, 0.05}));
  EXPECT_EQ(j["candidates"], 3);
  EXPECT_EQ(j["partial_models"], 2);
  EXPECT_EQ(j["first_seen"], 3.5);
  EXPECT_EQ(j["last_seen"], 9.0);
  EXPECT_EQ(j["color"], nlohmann::json({11, 201, 85}));
  EXPECT_FALSE(j.contains("job_id"));
  EXPECT_FALSE(j.contains("streams"));
  s.set_job_id(9);
  s.add_streams("kitchen");
  j = ObjectSummaryJson(s);
  EXPECT_EQ(j["job_id"], 9);
  EXPECT_EQ(j["streams"], nlohmann::json({"kitchen"}));
  s.clear_color();
  EXPECT_FALSE(ObjectSummaryJson(s).contains("color"));
}

TEST(ParseColor, TriplesAndNames) {
  auto rgb = ParseColor("0,128,255");
  ASSERT_TRUE(rgb.ok()) << rgb.status();
  EXPECT_EQ(*rgb, (std::array<uint32_t, 3>{0, 128, 255}));
  for (const char* name : {"red", "green", "blue", "yellow", "white", "black", "gray", "grey",
                           "orange", "purple", "brown", "Red"}) {
    EXPECT_TRUE(ParseColor(name).ok()) << name;
  }
  EXPECT_EQ(*ParseColor("gray"), *ParseColor("128,128,128"));
}

TEST(ParseColor, BadInputNamesTheFlag) {
  for (const char* bad : {"256,0,0", "1,2", "1,2,3,4", "a,b,c", "-1,0,0", "magenta", ""}) {
    const auto rgb = ParseColor(bad, "--color");
    ASSERT_FALSE(rgb.ok()) << bad;
    EXPECT_EQ(rgb.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(std::string(rgb.status().message()).rfind("--color must be R,G,B", 0), 0u) << bad;
  }
}

TEST(ParseBox, SixNumbersInOrder) {
  auto box = ParseBox("-1,-2,0,1,2,1.5");
  ASSERT_TRUE(box.ok()) << box.status();
  EXPECT_EQ(*box, (std::array<double, 6>{-1, -2, 0, 1, 2, 1.5}));
  EXPECT_TRUE(ParseBox("1,1,1,1,1,1").ok());  // a point is a box
}

TEST(ParseBox, BadInputSaysWhat) {
  EXPECT_EQ(std::string(ParseBox("1,2,3").status().message()),
            "--box must be 6 numbers X0,Y0,Z0,X1,Y1,Z1 (two corners, metres), got 3 in '1,2,3'");
  EXPECT_EQ(std::string(ParseBox("0,0,0,1,x,1").status().message()),
            "--box: 'x' is not a number (in '0,0,0,1,x,1')");
  EXPECT_EQ(std::string(ParseBox("0,3,0,1,2,1").status().message()),
            "--box: Y0 (3) is larger than Y1 (2)");
  EXPECT_FALSE(ParseBox("0,0,0,1,1,nan").ok());
}

}  // namespace
}  // namespace lrod::client
