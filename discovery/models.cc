#include "discovery/models.h"

#include <algorithm>
#include <optional>

#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include "absl/strings/str_cat.h"
#include "discovery/features.h"
#include "discovery/outlier_filter.h"
#include "discovery/point_search.h"

namespace lrod::discovery {
namespace {

using CloudXyz = pcl::PointCloud<pcl::PointXYZ>;
using CloudRgb = pcl::PointCloud<pcl::PointXYZRGB>;

CloudXyz::Ptr Subsampled(const std::vector<Eigen::Vector3f>& points, int max_points) {
  auto cloud = std::make_shared<CloudXyz>();
  const size_t n = points.size();
  const size_t step = std::max<size_t>(1, (n + max_points - 1) / std::max(1, max_points));
  cloud->reserve(n / step + 1);
  for (size_t i = 0; i < n; i += step) {
    cloud->push_back(pcl::PointXYZ(points[i].x(), points[i].y(), points[i].z()));
  }
  return cloud;
}

// Point-to-point ICP onto one fixed cloud, whose search tree is built once for all the clouds
// aligned onto it.
class Aligner {
 public:
  Aligner(const std::vector<Eigen::Vector3f>& fixed, const ModelOptions& options)
      : options_(options), usable_(fixed.size() >= 10) {
    if (!usable_) return;
    const CloudXyz::Ptr target = Subsampled(fixed, options.icp_max_points * 8);
    icp_.setInputTarget(target);
    // Built once here; force_no_recompute keeps PCL from rebuilding it on every align(). Its
    // grid answers the queries with a correspondence within reach.
    auto tree = std::make_shared<DirectKdTree>(options.icp_max_correspondence);
    tree->setInputCloud(target);
    icp_.setSearchMethodTarget(tree, /*force_no_recompute=*/true);
    icp_.setMaxCorrespondenceDistance(options.icp_max_correspondence);
    icp_.setMaximumIterations(options.icp_max_iterations);
    icp_.setTransformationEpsilon(1e-8);
  }

  // The correction that moves `moving` onto the fixed cloud; identity when ICP fails or the
  // correction is implausible (too large, or too few points paired).
  Eigen::Isometry3f Refine(const std::vector<Eigen::Vector3f>& moving) {
    if (!usable_ || moving.size() < 10) return Eigen::Isometry3f::Identity();
    icp_.setInputSource(Subsampled(moving, options_.icp_max_points));
    CloudXyz aligned;
    icp_.align(aligned);
    if (!icp_.hasConverged()) return Eigen::Isometry3f::Identity();
    Eigen::Isometry3f t(icp_.getFinalTransformation());
    // How far the correction moves the cloud: its effect on the centroid plus the rotation's
    // effect at the cloud's radius.
    Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
    for (const auto& p : moving) centroid += p;
    centroid /= static_cast<float>(moving.size());
    float radius = 0.0f;
    for (const auto& p : moving) radius = std::max(radius, (p - centroid).norm());
    const float shift = (t * centroid - centroid).norm();
    const float angle = Eigen::AngleAxisf(t.rotation()).angle();
    if (shift + angle * radius > options_.icp_max_correction) return Eigen::Isometry3f::Identity();
    const auto& correspondences = *icp_.correspondences_;
    const double paired = static_cast<double>(correspondences.size()) /
                          static_cast<double>(std::max<size_t>(1, aligned.size()));
    if (paired < options_.icp_min_inlier_ratio) return Eigen::Isometry3f::Identity();
    return t;
  }

 private:
  // Exposes the correspondences of the last iteration (protected in PCL).
  struct Icp : pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> {
    using pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>::correspondences_;
  };
  ModelOptions options_;
  bool usable_;
  Icp icp_;
};

PointModel ModelOf(const VoxelColorGrid& grid) {
  PointModel model;
  grid.Extract(model.points, model.colors);
  return model;
}

Eigen::Vector3f Centroid(const std::vector<Eigen::Vector3f>& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& p : points) sum += p.cast<double>();
  return points.empty() ? Eigen::Vector3f::Zero()
                        : Eigen::Vector3f((sum / static_cast<double>(points.size())).cast<float>());
}

}  // namespace

absl::Status ModelOptions::Validate() const {
  if (!(voxel_size > 0.0f)) {
    return absl::InvalidArgumentError(absl::StrCat("models.voxel_size must be > 0, got ", voxel_size));
  }
  if (icp_max_iterations < 1) {
    return absl::InvalidArgumentError("models.icp_max_iterations must be >= 1");
  }
  if (!(icp_max_correspondence > 0.0f)) {
    return absl::InvalidArgumentError("models.icp_max_correspondence must be > 0");
  }
  if (icp_max_points < 10) return absl::InvalidArgumentError("models.icp_max_points must be >= 10");
  if (!(icp_max_correction > 0.0f)) {
    return absl::InvalidArgumentError("models.icp_max_correction must be > 0");
  }
  if (icp_min_inlier_ratio < 0.0f || icp_min_inlier_ratio > 1.0f) {
    return absl::InvalidArgumentError("models.icp_min_inlier_ratio must lie in [0, 1]");
  }
  if (outlier_neighbours < 0) return absl::InvalidArgumentError("models.outlier_neighbours must be >= 0");
  if (!(outlier_stddev > 0.0f)) return absl::InvalidArgumentError("models.outlier_stddev must be > 0");
  if (min_cell_support < 0) return absl::InvalidArgumentError("models.min_cell_support must be >= 0");
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const ModelOptions& o) {
  j = {{"voxel_size", o.voxel_size},
       {"icp_refine", o.icp_refine},
       {"icp_max_iterations", o.icp_max_iterations},
       {"icp_max_correspondence", o.icp_max_correspondence},
       {"icp_max_points", o.icp_max_points},
       {"icp_max_correction", o.icp_max_correction},
       {"icp_min_inlier_ratio", o.icp_min_inlier_ratio},
       {"outlier_neighbours", o.outlier_neighbours},
       {"outlier_stddev", o.outlier_stddev},
       {"min_cell_support", o.min_cell_support}};
}

void from_json(const nlohmann::json& j, ModelOptions& o) {
  o.voxel_size = j.value("voxel_size", o.voxel_size);
  o.icp_refine = j.value("icp_refine", o.icp_refine);
  o.icp_max_iterations = j.value("icp_max_iterations", o.icp_max_iterations);
  o.icp_max_correspondence = j.value("icp_max_correspondence", o.icp_max_correspondence);
  o.icp_max_points = j.value("icp_max_points", o.icp_max_points);
  o.icp_max_correction = j.value("icp_max_correction", o.icp_max_correction);
  o.icp_min_inlier_ratio = j.value("icp_min_inlier_ratio", o.icp_min_inlier_ratio);
  o.outlier_neighbours = j.value("outlier_neighbours", o.outlier_neighbours);
  o.outlier_stddev = j.value("outlier_stddev", o.outlier_stddev);
  o.min_cell_support = j.value("min_cell_support", o.min_cell_support);
}

PointModel MergeCandidates(std::span<const Candidate* const> members, const ModelOptions& options) {
  if (members.empty()) return {};
  // Members may hold camera-frame points only (the pipeline drops the world copy once the
  // features are computed): WorldPoints gives the same floats either way.
  auto point_count = [](const Candidate& c) { return std::max(c.points_world.size(), c.points_camera.size()); };
  size_t reference = 0;
  for (size_t i = 1; i < members.size(); ++i) {
    if (point_count(*members[i]) > point_count(*members[reference])) reference = i;
  }
  VoxelColorGrid grid(options.voxel_size);
  std::vector<Eigen::Vector3f> reference_scratch, scratch;
  const std::vector<Eigen::Vector3f>& reference_world = WorldPoints(*members[reference], reference_scratch);
  std::optional<Aligner> aligner;
  if (options.icp_refine && members.size() > 1) aligner.emplace(reference_world, options);
  // Cells (2 cm, where the odometry is within a cell) that enough members occupy.
  constexpr float kSupportCell = 0.02f;
  const bool filter = options.min_cell_support > 1 &&
                      members.size() > static_cast<size_t>(options.min_cell_support);
  std::vector<uint64_t> supported;
  if (filter) {
    std::vector<uint64_t> all;
    VoxelOccupancy scratch_cells;
    for (const Candidate* member : members) {
      const std::vector<uint64_t>& keys = OccupancyOf(*member, kSupportCell, scratch_cells).keys;
      all.insert(all.end(), keys.begin(), keys.end());
    }
    std::sort(all.begin(), all.end());
    for (size_t i = 0; i < all.size();) {
      size_t j = i;
      while (j < all.size() && all[j] == all[i]) ++j;
      if (j - i >= static_cast<size_t>(options.min_cell_support)) supported.push_back(all[i]);
      i = j;
    }
  }
  std::vector<Eigen::Vector3f> kept_points;
  std::vector<std::array<uint8_t, 3>> kept_colors;
  for (size_t i = 0; i < members.size(); ++i) {
    const Candidate& c = *members[i];
    const std::vector<Eigen::Vector3f>& world = i == reference ? reference_world : WorldPoints(c, scratch);
    Eigen::Isometry3f correction = Eigen::Isometry3f::Identity();
    if (aligner.has_value() && i != reference) correction = aligner->Refine(world);
    if (!filter) {
      grid.Add(world, c.colors, correction);
      continue;
    }
    kept_points.clear();
    kept_colors.clear();
    for (size_t k = 0; k < world.size(); ++k) {
      if (!std::binary_search(supported.begin(), supported.end(), OccupancyKey(world[k], kSupportCell))) continue;
      kept_points.push_back(world[k]);
      // Points past the colours stay past them: the grid greys those, as unfiltered.
      if (k < c.colors.size()) kept_colors.push_back(c.colors[k]);
    }
    grid.Add(kept_points, kept_colors, correction);
  }
  return ModelOf(grid);
}

struct ModelMerger::State {
  State(const PointModel& reference, const ModelOptions& options)
      : options(options), reference(reference), reference_centroid(Centroid(reference.points)),
        grid(options.voxel_size) {
    // Partial models of different visits can be far apart (drift, or the object was moved): the
    // centroid shift brings them together, ICP then needs a wider search.
    wide = options;
    wide.icp_max_correspondence = std::max(options.icp_max_correspondence, 0.03f);
    wide.icp_max_correction = std::max(options.icp_max_correction, 0.1f);
    // The centroid shift is a rough start; the global step has few models, so ICP may work harder.
    wide.icp_max_iterations = std::max(options.icp_max_iterations, 20);
    wide.icp_max_points = std::max(options.icp_max_points, 800);
  }
  ModelOptions options;
  ModelOptions wide;
  const PointModel& reference;
  Eigen::Vector3f reference_centroid;
  // Each aligned part goes straight into the grid: the transient is one part and the cells.
  VoxelColorGrid grid;
  std::optional<Aligner> aligner;  // built on the first part that needs it
};

ModelMerger::ModelMerger(const PointModel& reference, const ModelOptions& options)
    : state_(std::make_unique<State>(reference, options)) {}

ModelMerger::~ModelMerger() = default;

void ModelMerger::AddReference() {
  state_->grid.Add(state_->reference.points, state_->reference.colors, Eigen::Isometry3f::Identity());
}

void ModelMerger::Add(const PointModel& part) {
  State& s = *state_;
  Eigen::Isometry3f placement = Eigen::Isometry3f::Identity();
  placement.translation() = s.reference_centroid - Centroid(part.points);
  if (s.options.icp_refine) {
    std::vector<Eigen::Vector3f> shifted;
    shifted.reserve(part.size());
    for (const auto& p : part.points) shifted.push_back(placement * p);
    if (!s.aligner.has_value()) s.aligner.emplace(s.reference.points, s.wide);
    placement = s.aligner->Refine(shifted) * placement;
  }
  s.grid.Add(part.points, part.colors, placement);
}

PointModel ModelMerger::Finish() {
  const ModelOptions options = state_->options;  // a copy: the state goes next
  PointModel merged = ModelOf(state_->grid);
  state_.reset();  // the grid and the search tree go before the outlier filter's grid comes
  if (options.outlier_neighbours <= 0 || merged.size() <= static_cast<size_t>(options.outlier_neighbours)) {
    return merged;
  }
  // The points lie on the voxel lattice; cells of 1.5 voxels were the fastest (bench/outlier_bench).
  const std::vector<uint32_t> kept = StatisticalInliers(
      merged.points, options.outlier_neighbours, options.outlier_stddev, 1.5f * options.voxel_size);
  PointModel out;
  out.points.reserve(kept.size());
  out.colors.reserve(kept.size());
  for (const auto i : kept) {
    out.points.push_back(merged.points[i]);
    out.colors.push_back(merged.colors[i]);
  }
  return out;
}

PointModel MergeModels(std::span<const PointModel* const> parts, const ModelOptions& options) {
  if (parts.empty()) return {};
  size_t reference = 0;
  for (size_t i = 1; i < parts.size(); ++i) {
    if (parts[i]->size() > parts[reference]->size()) reference = i;
  }
  ModelMerger merger(*parts[reference], options);
  for (size_t i = 0; i < parts.size(); ++i) {
    if (i == reference) {
      merger.AddReference();
    } else {
      merger.Add(*parts[i]);
    }
  }
  return merger.Finish();
}

void SilencePclConsole() { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); }

Candidate ModelAsCandidate(const PointModel& model, uint64_t id) {
  Candidate c;
  c.id = id;
  c.points_world = model.points;
  c.colors = model.colors;
  return c;
}

}  // namespace lrod::discovery
