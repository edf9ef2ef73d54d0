#pragma once
// Θobjectness (our extension): "objects are bounded by physical edges". The candidate
// generator scores every candidate (Candidate::objectness: the share of its outline that is a
// depth jump down to something further away, missing depth, a support plane or a concave
// crease, times a size plausibility;
// candidate_generator.h); a partial model carries the mean over its candidates. Patches cut
// out of larger surfaces (cabinet fronts, shelf boards, a worktop's edge) score about 0.5,
// objects standing on a support about 1. Hard.

#include <memory>
#include <string_view>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "discovery/constraint.h"

namespace lrod::discovery {

// Node, hard: p = 1 when the candidate's objectness exceeds min_objectness, else 0.
class ObjectnessConstraint : public Constraint {
 public:
  static constexpr std::string_view kName = "objectness";
  static constexpr std::string_view kDescription =
      "the candidate's outline is mostly physical edges (the generator's objectness score; a "
      "partial model's is the mean of its candidates')";
  static constexpr ConstraintKind kKind = ConstraintKind::kNode;
  static constexpr double kCost = 1.0;
  struct Options {
    // Default 0.6: on the simulated kitchen (seeds 1, 3) and office (seed 1), every correct
    // object model's mean objectness was above 0.64, while 10-15 junk models per run lay
    // below 0.6 (BENCHMARKS.md). In [0, 1).
    float min_objectness = 0.6f;
    absl::Status Validate() const;
  };
  static absl::StatusOr<std::unique_ptr<Constraint>> Create(const Options& options);

  explicit ObjectnessConstraint(const Options& options) : options_(options) {}
  ConstraintKind kind() const override { return kKind; }
  double NodeProbability(const Candidate& h) const override;

 private:
  const Options options_;
};
void to_json(nlohmann::json& j, const ObjectnessConstraint::Options& o);
void from_json(const nlohmann::json& j, ObjectnessConstraint::Options& o);

}  // namespace lrod::discovery
