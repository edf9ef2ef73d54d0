#include "client/object_query.h"

#include <cmath>
#include <cstdlib>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace lrod::client {

v1::ObjectSummary ToObjectSummary(const results::ObjectRecord& o) {
  v1::ObjectSummary s;
  s.set_object_id(o.id);
  for (int i = 0; i < 3; ++i) s.add_centroid(o.centroid[i]);
  for (int i = 0; i < 3; ++i) s.add_size(o.size[i]);
  s.set_candidates(o.cluster_size());
  s.set_partial_models(o.partial_models);
  s.set_first_seen(o.first_seen);
  s.set_last_seen(o.last_seen);
  if (!o.cloud.colors.empty()) {
    std::array<double, 3> sum = {0, 0, 0};
    for (const auto& c : o.cloud.colors) {
      for (int i = 0; i < 3; ++i) sum[i] += c[i];
    }
    const double n = static_cast<double>(o.cloud.colors.size());
    for (int i = 0; i < 3; ++i) s.add_color(static_cast<uint32_t>(std::lround(sum[i] / n)));
  }
  s.set_points(o.cloud.points.size());
  return s;
}

nlohmann::json ObjectSummaryJson(const v1::ObjectSummary& o) {
  nlohmann::json j = {
      {"id", o.object_id()},
      {"centroid", std::vector<double>(o.centroid().begin(), o.centroid().end())},
      {"size", std::vector<double>(o.size().begin(), o.size().end())},
      {"candidates", o.candidates()},
      {"partial_models", o.partial_models()},
      {"first_seen", o.first_seen()},
      {"last_seen", o.last_seen()}};
  if (o.color_size() == 3) j["color"] = std::vector<uint32_t>(o.color().begin(), o.color().end());
  if (o.job_id() != 0) j["job_id"] = o.job_id();
  if (o.streams_size() > 0) {
    j["streams"] = std::vector<std::string>(o.streams().begin(), o.streams().end());
  }
  return j;
}

bool NamedColor(const std::string& name, std::array<uint32_t, 3>* rgb) {
  // Typical colours of household objects under indoor light rather than pure primaries, so
  // that the default tolerance (60) finds what a person calls by the name.
  static const struct {
    const char* name;
    std::array<uint32_t, 3> rgb;
  } kNames[] = {
      {"red", {200, 30, 30}},     {"green", {40, 150, 60}},   {"blue", {30, 70, 190}},
      {"yellow", {230, 200, 40}}, {"white", {235, 235, 235}}, {"black", {25, 25, 25}},
      {"gray", {128, 128, 128}},  {"grey", {128, 128, 128}},  {"orange", {240, 130, 30}},
      {"purple", {120, 50, 150}}, {"brown", {120, 75, 40}},
  };
  const std::string lower = absl::AsciiStrToLower(name);
  for (const auto& entry : kNames) {
    if (lower == entry.name) {
      *rgb = entry.rgb;
      return true;
    }
  }
  return false;
}

absl::StatusOr<std::array<uint32_t, 3>> ParseColor(const std::string& text,
                                                   const std::string& flag) {
  std::array<uint32_t, 3> rgb;
  if (NamedColor(std::string(absl::StripAsciiWhitespace(text)), &rgb)) return rgb;
  const std::vector<std::string> parts = absl::StrSplit(text, ',');
  const auto bad = [&] {
    return absl::InvalidArgumentError(absl::StrCat(
        flag, " must be R,G,B with each 0-255 or one of red green blue yellow white black gray "
              "orange purple brown, got '",
        text, "'"));
  };
  if (parts.size() != 3) return bad();
  for (int i = 0; i < 3; ++i) {
    uint32_t v = 0;
    if (!absl::SimpleAtoi(parts[i], &v) || v > 255) return bad();
    rgb[i] = v;
  }
  return rgb;
}

absl::StatusOr<std::array<double, 6>> ParseBox(const std::string& text, const std::string& flag) {
  const std::vector<std::string> parts = absl::StrSplit(text, ',');
  if (parts.size() != 6) {
    return absl::InvalidArgumentError(absl::StrCat(
        flag, " must be 6 numbers X0,Y0,Z0,X1,Y1,Z1 (two corners, metres), got ", parts.size(),
        " in '", text, "'"));
  }
  std::array<double, 6> box;
  for (int i = 0; i < 6; ++i) {
    if (!absl::SimpleAtod(parts[i], &box[i]) || !std::isfinite(box[i])) {
      return absl::InvalidArgumentError(
          absl::StrCat(flag, ": '", parts[i], "' is not a number (in '", text, "')"));
    }
  }
  static const char* kAxis[] = {"X", "Y", "Z"};
  for (int i = 0; i < 3; ++i) {
    if (box[i] > box[i + 3]) {
      return absl::InvalidArgumentError(absl::StrCat(flag, ": ", kAxis[i], "0 (", box[i],
                                                     ") is larger than ", kAxis[i], "1 (",
                                                     box[i + 3], ")"));
    }
  }
  return box;
}

}  // namespace lrod::client
