#include "discovery/constraints/support.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "discovery/constraints/options_json.h"
#include "discovery/features.h"

namespace lrod::discovery {
namespace {

bool InRange(float v, float low, float high) { return std::isfinite(v) && v >= low && v <= high; }

}  // namespace

absl::Status SupportOptions::Validate() const {
  if (!(max_height > 0.0f) || !std::isfinite(max_height)) {
    return absl::InvalidArgumentError(absl::StrCat("max_height must be > 0 metres, got ", max_height));
  }
  if (!(tolerance >= 0.0f) || !std::isfinite(tolerance)) {
    return absl::InvalidArgumentError(absl::StrCat("tolerance must be >= 0 metres, got ", tolerance));
  }
  if (!(min_fraction > 0.0f && min_fraction <= 1.0f)) {
    return absl::InvalidArgumentError(absl::StrCat("min_fraction must lie in (0, 1], got ", min_fraction));
  }
  if (!(base_quantile >= 0.0f && base_quantile < 1.0f)) {
    return absl::InvalidArgumentError(
        absl::StrCat("base_quantile must lie in [0, 1), got ", base_quantile));
  }
  if (max_base_height.has_value() && !InRange(*max_base_height, 0.0f, max_height)) {
    return absl::InvalidArgumentError(absl::StrCat("max_base_height must lie in [0, max_height = ",
                                                   max_height, "], got ", *max_base_height));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const SupportOptions& o) {
  j = {{"max_height", o.max_height},
       {"tolerance", o.tolerance},
       {"min_fraction", o.min_fraction},
       {"base_quantile", o.base_quantile},
       {"max_base_height", o.max_base_height.has_value() ? nlohmann::json(*o.max_base_height)
                                                         : nlohmann::json(nullptr)}};
}

void from_json(const nlohmann::json& j, SupportOptions& o) {
  CheckOptionFields(j, {"max_height", "tolerance", "min_fraction", "base_quantile", "max_base_height"});
  const SupportOptions d;
  o.max_height = j.value("max_height", d.max_height);
  o.tolerance = j.value("tolerance", d.tolerance);
  o.min_fraction = j.value("min_fraction", d.min_fraction);
  o.base_quantile = j.value("base_quantile", d.base_quantile);
  o.max_base_height = d.max_base_height;
  if (j.contains("max_base_height") && !j.at("max_base_height").is_null()) {
    o.max_base_height = j.at("max_base_height").get<float>();
  }
}

std::optional<float> SupportBase(const SupportPlane& plane, std::span<const Eigen::Vector3f> points,
                                 const SupportOptions& o, std::vector<float>& heights) {
  heights.clear();
  size_t inside = 0;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    const float h = plane.HeightOf(p);
    heights.push_back(h);
    if (h >= -o.tolerance && h <= o.max_height) ++inside;
  }
  if (heights.empty()) return std::nullopt;
  if (static_cast<double>(inside) < static_cast<double>(o.min_fraction) * heights.size()) {
    return std::nullopt;
  }
  const size_t k = std::min(heights.size() - 1,
                            static_cast<size_t>(std::floor(o.base_quantile * heights.size())));
  std::nth_element(heights.begin(), heights.begin() + k, heights.end());
  const float base = heights[k];
  // A candidate reaching through the plane (a chair leg below a table) is not on it.
  if (base < -o.tolerance || base > o.max_base_height.value_or(o.max_height)) return std::nullopt;
  return base;
}

bool IsSupported(const Candidate& h, const SupportOptions& options, bool horizontal_only) {
  if (h.support_planes.empty()) return false;
  std::vector<Eigen::Vector3f> scratch;
  const std::vector<Eigen::Vector3f>& points = CameraPoints(h, scratch);
  if (points.empty()) return false;
  std::vector<float> heights;
  heights.reserve(points.size());
  for (const SupportPlane& plane : h.support_planes) {
    if (horizontal_only && plane.vertical) continue;
    if (SupportBase(plane, points, options, heights).has_value()) return true;
  }
  return false;
}

absl::StatusOr<std::unique_ptr<Constraint>> SupportConstraint::Create(const Options& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  return std::make_unique<SupportConstraint>(options);
}

double SupportConstraint::NodeProbability(const Candidate& h) const {
  return IsSupported(h, options_, /*horizontal_only=*/false) ? 1.0 : 0.0;
}

}  // namespace lrod::discovery
