#pragma once
// Θsupport (paper §VI-A): "objects have surfaces of support". A candidate is supported when it
// lies on, or at most 50 cm above, one of the large planes found in its frame (floors, tables,
// shelves, walls: Candidate::support_planes). Hard: p is 1 or 0.

#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "discovery/constraint.h"

namespace lrod::discovery {

// When a candidate counts as supported by a plane. Heights are signed distances to the plane in
// the camera frame (positive on the side the camera sees). Shared by Θsupport and Θtables.
struct SupportOptions {
  // Highest a point may lie above the plane, metres. Default 0.5 (the paper's 50 cm). > 0.
  float max_height = 0.5f;
  // How far below the plane a point may lie and still count as on it, metres: depth noise and
  // plane-fit error at 1-3 m are around 1 cm. Default 0.02. >= 0.
  float tolerance = 0.02f;
  // Share of the candidate's points whose height must lie in [-tolerance, max_height]: "most of
  // its points", robust to a few stray depth pixels. Default 0.8. In (0, 1].
  float min_fraction = 0.8f;
  // The candidate's base is this quantile of its heights (a robust lowest point). Default 0.05.
  // In [0, 1).
  float base_quantile = 0.05f;
  // The base must lie in [-tolerance, max_base_height]: a candidate reaching through the plane
  // (a chair leg below a table) is not on it. Unset (JSON null), the default, means max_height:
  // the paper's rule, "within 50 cm above the planes"; set it low (e.g. 0.05) to demand contact.
  // When set, in [0, max_height].
  std::optional<float> max_base_height;

  absl::Status Validate() const;
};
void to_json(nlohmann::json& j, const SupportOptions& o);
void from_json(const nlohmann::json& j, SupportOptions& o);

// The base of `points` (camera frame) above `plane`, its base_quantile of their heights, when
// the plane supports them under `options`; nullopt when it does not or no point is finite.
// `heights` is scratch.
std::optional<float> SupportBase(const SupportPlane& plane, std::span<const Eigen::Vector3f> points,
                                 const SupportOptions& options, std::vector<float>& heights);

// True when some plane of h.support_planes (only the non-vertical ones when `horizontal_only`)
// supports h under `options`. Uses points_camera (or pose^-1 * points_world). No points or no
// planes: false.
bool IsSupported(const Candidate& h, const SupportOptions& options, bool horizontal_only);

// Node, hard: p = 1 when a horizontal or vertical support plane of the frame supports the
// candidate, else 0.
class SupportConstraint : public Constraint {
 public:
  static constexpr std::string_view kName = "support";
  static constexpr std::string_view kDescription =
      "the candidate lies on or at most 0.5 m above a support plane of its frame (floor, table, "
      "shelf or wall)";
  static constexpr ConstraintKind kKind = ConstraintKind::kNode;
  static constexpr double kCost = 2.0;
  using Options = SupportOptions;
  static absl::StatusOr<std::unique_ptr<Constraint>> Create(const Options& options);

  explicit SupportConstraint(const Options& options) : options_(options) {}
  ConstraintKind kind() const override { return kKind; }
  double NodeProbability(const Candidate& h) const override;

 private:
  const Options options_;
};

}  // namespace lrod::discovery
