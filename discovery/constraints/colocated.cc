#include "discovery/constraints/colocated.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "discovery/constraints/options_json.h"
#include "discovery/features.h"

namespace lrod::discovery {

absl::Status ColocatedConstraint::Options::Validate() const {
  if (!(margin >= 0.0f && margin <= 0.5f)) {
    return absl::InvalidArgumentError(absl::StrCat("margin must lie in [0, 0.5] metres, got ", margin));
  }
  if (!(trim >= 0.0f && trim < 0.25f)) {
    return absl::InvalidArgumentError(absl::StrCat("trim must lie in [0, 0.25), got ", trim));
  }
  if (!(min_similarity >= 0.0f && min_similarity < 1.0f)) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_similarity must lie in [0, 1), got ", min_similarity));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const ColocatedConstraint::Options& o) {
  j = {{"margin", o.margin}, {"trim", o.trim}, {"min_similarity", o.min_similarity}};
}

void from_json(const nlohmann::json& j, ColocatedConstraint::Options& o) {
  CheckOptionFields(j, {"margin", "trim", "min_similarity"});
  const ColocatedConstraint::Options d;
  o.margin = j.value("margin", d.margin);
  o.trim = j.value("trim", d.trim);
  o.min_similarity = j.value("min_similarity", d.min_similarity);
}

absl::StatusOr<std::unique_ptr<Constraint>> ColocatedConstraint::Create(const Options& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  return std::make_unique<ColocatedConstraint>(options);
}

bool ColocatedConstraint::TrimmedBox(const Candidate& c, float trim, Box* box) {
  const CandidateFeatures& f = c.features;
  if (f.trimmed_box_fraction == trim) {  // cached by ComputeFeatures
    box->lo = f.trimmed_lo;
    box->hi = f.trimmed_hi;
    return f.trimmed_box_valid;
  }
  std::vector<Eigen::Vector3f> scratch;
  return TrimmedBounds(WorldPoints(c, scratch), trim, &box->lo, &box->hi);
}

double ColocatedConstraint::Similarity(const Box& a, const Box& b, float margin) {
  std::array<double, 3> r{};
  for (int k = 0; k < 3; ++k) {
    const double overlap = std::min(a.hi[k], b.hi[k]) - std::max(a.lo[k], b.lo[k]);
    if (overlap < -margin) return 0.0;  // a gap along this axis: two places
    const double shorter = std::min(a.hi[k] - a.lo[k], b.hi[k] - b.lo[k]);
    const double scale = shorter + margin;
    r[k] = scale > 0.0 ? std::clamp((overlap + margin) / scale, 0.0, 1.0) : 1.0;
  }
  std::sort(r.begin(), r.end());
  return r[1];
}

double ColocatedConstraint::EdgeProbability(const Candidate& a, const Candidate& b) const {
  Box box_a, box_b;
  if (!TrimmedBox(a, options_.trim, &box_a) || !TrimmedBox(b, options_.trim, &box_b)) return 0.0;
  const double s = Similarity(box_a, box_b, options_.margin);
  return s > options_.min_similarity ? s : 0.0;
}

}  // namespace lrod::discovery
