#pragma once
// Θstatic (paper §IV-A, §VI-C): "the scene is static for a few seconds". Two candidates of the
// same sequence that occupy the same place in the world frame are probably the same object.
// Soft.

#include <memory>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "discovery/constraint.h"

namespace lrod::discovery {

// Edge, soft: Vi, Vj are the occupied cells of a voxel grid over each candidate's world-frame
// points; s = |Vi ∩ Vj| / min(|Vi|, |Vj|) (1 when one lies inside the other); p = s when
// s > min_overlap, else 0. With tolerance_voxels t > 0 a cell of the smaller set counts when
// the other set has a cell at most t cells away on every axis (for equal sizes, the larger of
// the two directions), which absorbs registration error between visits (the global step). Reads features.occupancy when its voxel size matches, else
// computes the grids on local copies (slow path). No points: 0.
class StaticConstraint : public Constraint {
 public:
  static constexpr std::string_view kName = "static";
  static constexpr std::string_view kDescription =
      "the two candidates overlap in 3D (world-frame voxel grid, 2 cm): the scene is static";
  static constexpr ConstraintKind kKind = ConstraintKind::kEdge;
  static constexpr double kCost = 10.0;
  struct Options {
    // Cell size, metres: about the registration error of consecutive frames plus depth noise,
    // so one object seen twice shares most cells. Default 0.02. In (0, 1].
    float voxel_size = 0.02f;
    // s_min of the paper: overlaps at or below it give p = 0. Default 0.1: neighbouring objects
    // share at most a boundary layer of cells, a small share of either. In [0, 1).
    float min_overlap = 0.1f;
    // Cells of slack, see above. Default 0 (exact cells, the local step: one sequence shares one
    // odometry frame). In [0, 3].
    int tolerance_voxels = 0;
    absl::Status Validate() const;
  };
  static absl::StatusOr<std::unique_ptr<Constraint>> Create(const Options& options);

  explicit StaticConstraint(const Options& options) : options_(options) {}
  ConstraintKind kind() const override { return kKind; }
  double EdgeProbability(const Candidate& a, const Candidate& b) const override;
  // (tolerance_voxels + 1) voxels: two points in cells at most tolerance_voxels apart along
  // each axis lie less than that apart.
  std::optional<double> EdgeReach() const override;
  // s before min_overlap.
  double Overlap(const Candidate& a, const Candidate& b) const;

 private:
  const Options options_;
};
void to_json(nlohmann::json& j, const StaticConstraint::Options& o);
void from_json(const nlohmann::json& j, StaticConstraint::Options& o);

}  // namespace lrod::discovery
