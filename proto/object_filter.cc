#include "proto/object_filter.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"

namespace lrod::wire {
namespace {

absl::Status CheckFinite(double value, const char* field) {
  if (!std::isfinite(value)) {
    return absl::InvalidArgumentError(absl::StrCat("filter.", field, " must be a finite number"));
  }
  return absl::OkStatus();
}

absl::Status CheckSize(double value, const char* field) {
  if (!std::isfinite(value) || value < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("filter.", field, " must be a finite number >= 0, got ", value));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateObjectFilter(const v1::ObjectFilter& filter) {
  if (filter.has_seen_after()) {
    if (auto s = CheckFinite(filter.seen_after(), "seen_after"); !s.ok()) return s;
  }
  if (filter.has_seen_before()) {
    if (auto s = CheckFinite(filter.seen_before(), "seen_before"); !s.ok()) return s;
  }
  if (filter.has_min_size()) {
    if (auto s = CheckSize(filter.min_size(), "min_size"); !s.ok()) return s;
  }
  if (filter.has_max_size()) {
    if (auto s = CheckSize(filter.max_size(), "max_size"); !s.ok()) return s;
  }
  if (filter.has_min_size() && filter.has_max_size() && filter.min_size() > filter.max_size()) {
    return absl::InvalidArgumentError(absl::StrCat("filter.min_size (", filter.min_size(),
                                                   ") is larger than filter.max_size (",
                                                   filter.max_size(), ")"));
  }
  if (filter.color_size() != 0 && filter.color_size() != 3) {
    return absl::InvalidArgumentError(
        absl::StrCat("filter.color must have 3 numbers (R, G, B), got ", filter.color_size()));
  }
  for (int i = 0; i < filter.color_size(); ++i) {
    if (filter.color(i) > 255) {
      return absl::InvalidArgumentError(
          absl::StrCat("filter.color[", i, "] must be 0-255, got ", filter.color(i)));
    }
  }
  if (!std::isfinite(filter.color_tolerance()) || filter.color_tolerance() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "filter.color_tolerance must be a finite number >= 0, got ", filter.color_tolerance()));
  }
  if (filter.color_tolerance() != 0 && filter.color_size() == 0) {
    return absl::InvalidArgumentError("filter.color_tolerance is set but filter.color is not");
  }
  const bool has_min = filter.box_min_size() != 0, has_max = filter.box_max_size() != 0;
  if (has_min != has_max) {
    return absl::InvalidArgumentError(absl::StrCat(
        "filter.", has_min ? "box_min" : "box_max", " is set without filter.",
        has_min ? "box_max" : "box_min", ": a box needs both corners"));
  }
  if (has_min) {
    if (filter.box_min_size() != 3 || filter.box_max_size() != 3) {
      return absl::InvalidArgumentError(absl::StrCat(
          "filter.", filter.box_min_size() != 3 ? "box_min" : "box_max",
          " must have 3 numbers (x, y, z), got ",
          filter.box_min_size() != 3 ? filter.box_min_size() : filter.box_max_size()));
    }
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(filter.box_min(i)) || !std::isfinite(filter.box_max(i))) {
        return absl::InvalidArgumentError(
            absl::StrCat("filter.box_min and filter.box_max must be finite numbers (axis ", i, ")"));
      }
      if (filter.box_min(i) > filter.box_max(i)) {
        return absl::InvalidArgumentError(absl::StrCat(
            "filter.box_min[", i, "] (", filter.box_min(i), ") is larger than filter.box_max[", i,
            "] (", filter.box_max(i), ")"));
      }
    }
  }
  return absl::OkStatus();
}

bool ObjectMatches(const v1::ObjectSummary& object, const v1::ObjectFilter& filter) {
  if (!filter.stream().empty() &&
      std::find(object.streams().begin(), object.streams().end(), filter.stream()) ==
          object.streams().end()) {
    return false;
  }
  if (filter.job_id() != 0 && object.job_id() != filter.job_id()) return false;
  if (filter.has_seen_after() && !(object.last_seen() >= filter.seen_after())) return false;
  if (filter.has_seen_before() && !(object.first_seen() <= filter.seen_before())) return false;
  if (filter.has_min_size() || filter.has_max_size()) {
    double longest = 0.0;
    for (double side : object.size()) longest = std::max(longest, side);
    if (filter.has_min_size() && !(longest >= filter.min_size())) return false;
    if (filter.has_max_size() && !(longest <= filter.max_size())) return false;
  }
  if (filter.color_size() == 3) {
    if (object.color_size() != 3) return false;
    double squared = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double d = static_cast<double>(object.color(i)) - static_cast<double>(filter.color(i));
      squared += d * d;
    }
    const double tolerance =
        filter.color_tolerance() > 0 ? filter.color_tolerance() : kDefaultColorTolerance;
    if (!(squared <= tolerance * tolerance)) return false;
  }
  if (filter.box_min_size() == 3 && filter.box_max_size() == 3) {
    if (object.centroid_size() != 3) return false;
    for (int i = 0; i < 3; ++i) {
      const double c = object.centroid(i);
      if (!(c >= filter.box_min(i) && c <= filter.box_max(i))) return false;
    }
  }
  return true;
}

}  // namespace lrod::wire
