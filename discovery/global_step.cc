#include "discovery/global_step.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "discovery/constraints/shape3d.h"
#include "discovery/constraints/static.h"

namespace lrod::discovery {
namespace {

// Mean colour of a model in OpenCV's 8-bit LAB.
Eigen::Vector3f MeanLab(const PointModel& m) {
  if (m.colors.empty()) return Eigen::Vector3f::Zero();
  Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
  for (const auto& c : m.colors) rgb += Eigen::Vector3d(c[0], c[1], c[2]);
  rgb /= static_cast<double>(m.colors.size());
  cv::Mat pixel(1, 1, CV_8UC3, cv::Scalar(rgb.x(), rgb.y(), rgb.z()));
  cv::Mat lab;
  cv::cvtColor(pixel, lab, cv::COLOR_RGB2Lab);
  const cv::Vec3b v = lab.at<cv::Vec3b>(0, 0);
  return Eigen::Vector3f(v[0], v[1], v[2]);
}

float LongestSide(const PartialModel& p) {
  if (p.descriptor.features.geometry_computed) return p.descriptor.features.extent[0];
  Eigen::Vector3f centroid, size;
  CentroidAndExtent(p.model.points, &centroid, &size);
  return size.maxCoeff();
}

}  // namespace

absl::Status GlobalStepOptions::Validate() const {
  if (expression.empty()) return absl::InvalidArgumentError("global.expression is empty");
  if (!constraint_options.is_object()) {
    return absl::InvalidArgumentError("global.constraint_options must be an object keyed by constraint name");
  }
  if (!(blocking_max_size_ratio >= 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat("global.blocking_max_size_ratio must be >= 1, got ",
                                                   blocking_max_size_ratio));
  }
  if (!(blocking_max_color_distance > 0.0)) {
    return absl::InvalidArgumentError("global.blocking_max_color_distance must be > 0");
  }
  if (!std::isfinite(blocking_near_distance)) {
    return absl::InvalidArgumentError("global.blocking_near_distance must be finite");
  }
  if (min_object_candidates < 1) {
    return absl::InvalidArgumentError("global.min_object_candidates must be >= 1");
  }
  LROD_RETURN_IF_ERROR(csg.Validate());
  LROD_RETURN_IF_ERROR(clustering.Validate());
  return models.Validate();
}

FeatureOptions GlobalStepOptions::Features() const {
  FeatureOptions f = FeatureOptions::Global();
  if (constraint_options.contains("shape3d") && constraint_options["shape3d"].contains("voxel_size")) {
    f.global_fpfh =
        FpfhOptions::ForVoxelSize(constraint_options["shape3d"]["voxel_size"].get<float>());
  }
  // Only the descriptors Θ3D reads are kept: the same subset, a fraction of the memory.
  f.global_fpfh.max_descriptors = Shape3dConstraint::Options{}.max_descriptors;
  if (constraint_options.contains("shape3d") &&
      constraint_options["shape3d"].contains("max_descriptors")) {
    f.global_fpfh.max_descriptors = constraint_options["shape3d"]["max_descriptors"].get<int>();
  }
  // Θstatic reads the occupancy grid at its voxel size; caching it keeps the slow path out.
  if (constraint_options.contains("static") && constraint_options["static"].contains("voxel_size")) {
    f.occupancy_voxel_size = constraint_options["static"]["voxel_size"].get<float>();
  } else {
    f.occupancy_voxel_size = StaticConstraint::Options{}.voxel_size;
  }
  return f;
}

void to_json(nlohmann::json& j, const GlobalStepOptions& o) {
  j = {{"expression", o.expression},
       {"constraint_options", o.constraint_options},
       {"csg", o.csg},
       {"clustering", o.clustering},
       {"models", o.models},
       {"blocking_max_size_ratio", o.blocking_max_size_ratio},
       {"blocking_max_color_distance", o.blocking_max_color_distance},
       {"blocking_near_distance", o.blocking_near_distance},
       {"min_object_candidates", o.min_object_candidates}};
}

void from_json(const nlohmann::json& j, GlobalStepOptions& o) {
  o.expression = j.value("expression", o.expression);
  if (j.contains("constraint_options")) o.constraint_options = j.at("constraint_options");
  // In place: a partial object overrides only what it names, keeping this step's defaults.
  if (j.contains("csg")) from_json(j.at("csg"), o.csg);
  if (j.contains("clustering")) from_json(j.at("clustering"), o.clustering);
  if (j.contains("models")) o.models = j.at("models").get<ModelOptions>();
  o.blocking_max_size_ratio = j.value("blocking_max_size_ratio", o.blocking_max_size_ratio);
  o.blocking_max_color_distance = j.value("blocking_max_color_distance", o.blocking_max_color_distance);
  o.blocking_near_distance = j.value("blocking_near_distance", o.blocking_near_distance);
  o.min_object_candidates = j.value("min_object_candidates", o.min_object_candidates);
}

void CentroidAndExtent(const std::vector<Eigen::Vector3f>& points, Eigen::Vector3f* centroid,
                       Eigen::Vector3f* size) {
  if (points.empty()) {
    *centroid = Eigen::Vector3f::Zero();
    *size = Eigen::Vector3f::Zero();
    return;
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Vector3f lo = points[0], hi = points[0];
  for (const auto& p : points) {
    sum += p.cast<double>();
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  *centroid = (sum / static_cast<double>(points.size())).cast<float>();
  *size = hi - lo;
}

absl::StatusOr<GlobalStepResult> RunGlobalStep(std::span<const PartialModel> partial_models,
                                               const BoundExpression& theta,
                                               const GlobalStepOptions& options) {
  GlobalStepResult result;
  const size_t n = partial_models.size();
  std::vector<Candidate> nodes;
  nodes.reserve(n);
  for (const PartialModel& p : partial_models) nodes.push_back(p.descriptor);
  for (size_t i = 0; i < n; ++i) nodes[i].id = i;  // constraints see node indices

  // Blocking: Θ0 of the object CSG. Sorted by longest side, each model is paired only with the
  // following ones up to the size ratio, and of those only with the ones of similar colour.
  std::vector<float> longest(n);
  std::vector<Eigen::Vector3f> lab(n);
  for (size_t i = 0; i < n; ++i) {
    longest[i] = LongestSide(partial_models[i]);
    lab[i] = MeanLab(partial_models[i].model);
  }
  std::vector<uint32_t> by_size(n);
  std::iota(by_size.begin(), by_size.end(), 0u);
  std::stable_sort(by_size.begin(), by_size.end(),
                   [&](uint32_t a, uint32_t b) { return longest[a] < longest[b]; });
  Csg theta0;
  theta0.num_candidates = n;
  theta0.nodes.resize(n);
  std::iota(theta0.nodes.begin(), theta0.nodes.end(), 0u);
  theta0.node_weights.assign(n, 1.0);
  ConstraintCounter& blocking = result.counters.edge["blocking"];
  for (size_t x = 0; x < n; ++x) {
    const uint32_t a = by_size[x];
    for (size_t y = x + 1; y < n; ++y) {
      const uint32_t b = by_size[y];
      if (longest[b] > longest[a] * options.blocking_max_size_ratio) break;
      ++blocking.evaluations;
      if ((lab[a] - lab[b]).norm() > options.blocking_max_color_distance) {
        ++blocking.rejections;
        continue;
      }
      ++blocking.passes;
      theta0.edges.push_back({std::min(a, b), std::max(a, b), 1.0});
    }
  }
  if (options.blocking_near_distance >= 0.0) {
    // Boxes grown by half the margin each intersect when the grown-by-margin ones would touch.
    const float half = static_cast<float>(0.5 * options.blocking_near_distance);
    std::vector<Eigen::Vector3f> lo(n), hi(n);
    for (size_t i = 0; i < n; ++i) {
      const auto& points = partial_models[i].model.points;
      lo[i] = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
      hi[i] = -lo[i];
      for (const auto& p : points) {
        lo[i] = lo[i].cwiseMin(p);
        hi[i] = hi[i].cwiseMax(p);
      }
      lo[i] -= Eigen::Vector3f::Constant(half);
      hi[i] += Eigen::Vector3f::Constant(half);
    }
    std::vector<uint32_t> by_x(n);
    std::iota(by_x.begin(), by_x.end(), 0u);
    std::stable_sort(by_x.begin(), by_x.end(), [&](uint32_t a, uint32_t b) { return lo[a].x() < lo[b].x(); });
    for (size_t x = 0; x < n; ++x) {
      const uint32_t a = by_x[x];
      if (partial_models[a].model.empty()) continue;
      for (size_t y = x + 1; y < n && lo[by_x[y]].x() <= hi[a].x(); ++y) {
        const uint32_t b = by_x[y];
        if (partial_models[b].model.empty()) continue;
        if ((lo[a].array() > hi[b].array()).any() || (lo[b].array() > hi[a].array()).any()) continue;
        theta0.edges.push_back({std::min(a, b), std::max(a, b), 1.0});
      }
    }
  }
  std::sort(theta0.edges.begin(), theta0.edges.end(), [](const CsgEdge& p, const CsgEdge& q) {
    return p.a != q.a ? p.a < q.a : p.b < q.b;
  });
  // A pair both near and alike is one edge.
  theta0.edges.erase(std::unique(theta0.edges.begin(), theta0.edges.end(),
                                 [](const CsgEdge& p, const CsgEdge& q) { return p.a == q.a && p.b == q.b; }),
                     theta0.edges.end());
  blocking.passes = theta0.edges.size();
  blocking.evaluations = blocking.passes + blocking.rejections;

  const Csg graph = BuildCsgCascade(nodes, theta0, theta, options.csg, &result.counters);
  result.csg_edges = graph.num_edges();
  // Partial models that fail Θglobal's node part are dropped, as Algorithm 2 drops nodes.
  LROD_ASSIGN_OR_RETURN(std::vector<std::vector<uint32_t>> clusters,
                        ClusterCsg(graph, options.clustering));

  uint64_t next_id = 1;
  for (const std::vector<uint32_t>& cluster : clusters) {
    ObjectModel object;
    std::vector<const PointModel*> parts;
    for (uint32_t i : cluster) {
      const PartialModel& p = partial_models[i];
      parts.push_back(&p.model);
      object.partial_model_ids.push_back(p.id);
      object.candidate_ids.insert(object.candidate_ids.end(), p.candidate_ids.begin(),
                                  p.candidate_ids.end());
      object.sequence_ids.push_back(p.sequence_id);
      if (object.partial_model_ids.size() == 1) {
        object.first_seen = p.first_seen;
        object.last_seen = p.last_seen;
      }
      object.first_seen = std::min(object.first_seen, p.first_seen);
      object.last_seen = std::max(object.last_seen, p.last_seen);
    }
    if (static_cast<int>(object.candidate_ids.size()) < options.min_object_candidates) continue;
    std::sort(object.partial_model_ids.begin(), object.partial_model_ids.end());
    std::sort(object.candidate_ids.begin(), object.candidate_ids.end());
    std::sort(object.sequence_ids.begin(), object.sequence_ids.end());
    object.sequence_ids.erase(std::unique(object.sequence_ids.begin(), object.sequence_ids.end()),
                              object.sequence_ids.end());
    object.model = MergeModels(parts, options.models);
    CentroidAndExtent(object.model.points, &object.centroid, &object.size);
    object.id = next_id++;
    result.objects.push_back(std::move(object));
  }
  return result;
}

}  // namespace lrod::discovery
