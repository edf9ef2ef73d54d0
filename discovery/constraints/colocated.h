#pragma once
// Θcolocated (our extension for the global step): two views of one object from different sides
// occupy one place in the world frame even where their surfaces share no voxel (the front and
// the back of a jar), which Θstatic's voxel overlap misses. Two neighbouring objects leave a gap
// between their boxes along the axis that separates them. Soft.

#include <memory>
#include <string_view>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "discovery/constraint.h"

namespace lrod::discovery {

// Edge, soft. Each candidate's box is the world-frame axis-aligned box of its points between the
// trim and 1 - trim quantiles on each axis (a few stray points do not stretch it). On each axis
// k the intervals overlap by o_k (negative for a gap) and r_k = (o_k + margin) / (shorter
// interval + margin), clamped to [0, 1]. When some axis has a gap wider than margin the boxes
// are apart: p = 0. Otherwise s = the second-largest r_k: the boxes overlap on at least two axes
// (the third may only touch: front and back views meet at the object's middle); p = s when
// s > min_similarity, else 0. Fewer than 3 points: 0.
//
// It says nothing of appearance: a cup on a plate is colocated, so Θglobal pairs it with app.
class ColocatedConstraint : public Constraint {
 public:
  static constexpr std::string_view kName = "colocated";
  static constexpr std::string_view kDescription =
      "the two candidates' world boxes touch and overlap on two axes: one place, any side seen";
  static constexpr ConstraintKind kKind = ConstraintKind::kEdge;
  static constexpr double kCost = 5.0;
  struct Options {
    // Slack for registration error between visits, metres: gaps up to it count as touching.
    // Default 0.02 (Θstatic's 2 cm cells with one cell of tolerance). In [0, 0.5].
    float margin = 0.02f;
    // Share of points ignored at each end of each axis. Default 0.02. In [0, 0.25).
    float trim = 0.02f;
    // p = 0 when s is at or below it. Default 0 (let the CSG's p_min decide). In [0, 1).
    float min_similarity = 0.0f;
    absl::Status Validate() const;
  };
  static absl::StatusOr<std::unique_ptr<Constraint>> Create(const Options& options);

  explicit ColocatedConstraint(const Options& options) : options_(options) {}
  ConstraintKind kind() const override { return kKind; }
  double EdgeProbability(const Candidate& a, const Candidate& b) const override;

  struct Box {
    Eigen::Vector3f lo = Eigen::Vector3f::Zero();
    Eigen::Vector3f hi = Eigen::Vector3f::Zero();
  };
  // The trimmed box of the candidate's world points (features.h TrimmedBounds; the cached one
  // when ComputeFeatures made it at this trim); false when it has fewer than 3 points.
  static bool TrimmedBox(const Candidate& c, float trim, Box* box);
  // s of two boxes (before min_similarity), 0 when they are apart.
  static double Similarity(const Box& a, const Box& b, float margin);

 private:
  const Options options_;
};
void to_json(nlohmann::json& j, const ColocatedConstraint::Options& o);
void from_json(const nlohmann::json& j, ColocatedConstraint::Options& o);

}  // namespace lrod::discovery
