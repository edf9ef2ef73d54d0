#include "discovery/constraints/static.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "discovery/constraints/options_json.h"
#include "discovery/features.h"

namespace lrod::discovery {

absl::Status StaticConstraint::Options::Validate() const {
  if (!(voxel_size > 0.0f && voxel_size <= 1.0f)) {
    return absl::InvalidArgumentError(
        absl::StrCat("voxel_size must lie in (0, 1] metres, got ", voxel_size));
  }
  if (!(min_overlap >= 0.0f && min_overlap < 1.0f)) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_overlap must lie in [0, 1), got ", min_overlap));
  }
  if (tolerance_voxels < 0 || tolerance_voxels > 3) {
    return absl::InvalidArgumentError(
        absl::StrCat("tolerance_voxels must lie in [0, 3], got ", tolerance_voxels));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const StaticConstraint::Options& o) {
  j = {{"voxel_size", o.voxel_size},
       {"min_overlap", o.min_overlap},
       {"tolerance_voxels", o.tolerance_voxels}};
}

void from_json(const nlohmann::json& j, StaticConstraint::Options& o) {
  CheckOptionFields(j, {"voxel_size", "min_overlap", "tolerance_voxels"});
  const StaticConstraint::Options d;
  o.voxel_size = j.value("voxel_size", d.voxel_size);
  o.min_overlap = j.value("min_overlap", d.min_overlap);
  o.tolerance_voxels = j.value("tolerance_voxels", d.tolerance_voxels);
}

absl::StatusOr<std::unique_ptr<Constraint>> StaticConstraint::Create(const Options& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  return std::make_unique<StaticConstraint>(options);
}

double StaticConstraint::Overlap(const Candidate& a, const Candidate& b) const {
  VoxelOccupancy scratch_a, scratch_b;
  const VoxelOccupancy& va = OccupancyOf(a, options_.voxel_size, scratch_a);
  const VoxelOccupancy& vb = OccupancyOf(b, options_.voxel_size, scratch_b);
  return OccupancyOverlap(va.keys, vb.keys, options_.tolerance_voxels);
}

std::optional<double> StaticConstraint::EdgeReach() const {
  return (options_.tolerance_voxels + 1) * static_cast<double>(options_.voxel_size);
}

double StaticConstraint::EdgeProbability(const Candidate& a, const Candidate& b) const {
  const double s = Overlap(a, b);
  return s > options_.min_overlap ? s : 0.0;
}

}  // namespace lrod::discovery
