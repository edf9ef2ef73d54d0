#include "discovery/constraints/objectness.h"

#include "absl/strings/str_cat.h"
#include "discovery/constraints/options_json.h"

namespace lrod::discovery {

absl::Status ObjectnessConstraint::Options::Validate() const {
  if (!(min_objectness >= 0.0f && min_objectness < 1.0f)) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_objectness must lie in [0, 1), got ", min_objectness));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const ObjectnessConstraint::Options& o) {
  j = {{"min_objectness", o.min_objectness}};
}

void from_json(const nlohmann::json& j, ObjectnessConstraint::Options& o) {
  CheckOptionFields(j, {"min_objectness"});
  o.min_objectness = j.value("min_objectness", ObjectnessConstraint::Options{}.min_objectness);
}

absl::StatusOr<std::unique_ptr<Constraint>> ObjectnessConstraint::Create(const Options& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  return std::make_unique<ObjectnessConstraint>(options);
}

double ObjectnessConstraint::NodeProbability(const Candidate& h) const {
  return h.objectness > options_.min_objectness ? 1.0 : 0.0;
}

}  // namespace lrod::discovery
