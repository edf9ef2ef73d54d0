#include "discovery/global_step.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "common/thread_pool.h"
#include "discovery/constraints/app.h"
#include "discovery/constraints/colocated.h"
#include "discovery/constraints/options_json.h"
#include "discovery/constraints/shape3d.h"
#include "discovery/constraints/static.h"

namespace lrod::discovery {
namespace {

// The app constraint's bin count in Θglobal's options (its default when not set).
int AppBins(const nlohmann::json& constraint_options) {
  if (constraint_options.contains("app") && constraint_options["app"].contains("bins") &&
      constraint_options["app"]["bins"].is_number_integer()) {
    return constraint_options["app"]["bins"].get<int>();
  }
  return AppConstraint::Options{}.bins;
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
  if (!(join_dropped_p_min >= 0.0 && join_dropped_p_min <= 1.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("global.join_dropped_p_min must lie in [0, 1], got ", join_dropped_p_min));
  }
  if (threads < 0) return absl::InvalidArgumentError(absl::StrCat("global.threads must be >= 0, got ", threads));
  if (const int bins = AppBins(constraint_options); bins != 6 && bins != 10) {
    return absl::InvalidArgumentError(absl::StrCat(
        "global.constraint_options.app.bins must be 6 or 10 (the cached histograms), got ", bins));
  }
  LROD_RETURN_IF_ERROR(csg.Validate());
  LROD_RETURN_IF_ERROR(clustering.Validate());
  LROD_RETURN_IF_ERROR(sequence_alignment.Validate());
  return models.Validate();
}

FeatureOptions GlobalStepOptions::Features() const {
  FeatureOptions f = FeatureOptions::Global();
  f.lab_histogram_6 = AppBins(constraint_options) == 6;
  f.lab_histogram_10 = !f.lab_histogram_6;
  f.trimmed_box_fraction = ColocatedConstraint::Options{}.trim;
  if (constraint_options.contains("colocated") && constraint_options["colocated"].contains("trim")) {
    f.trimmed_box_fraction = constraint_options["colocated"]["trim"].get<float>();
  }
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
       {"min_object_candidates", o.min_object_candidates},
       {"join_dropped_p_min", o.join_dropped_p_min},
       {"sequence_alignment", o.sequence_alignment},
       {"threads", o.threads}};
}

void from_json(const nlohmann::json& j, GlobalStepOptions& o) {
  CheckOptionFields(j, {"expression", "constraint_options", "csg", "clustering", "models", "blocking_max_size_ratio",
                        "blocking_max_color_distance", "blocking_near_distance", "min_object_candidates",
                        "join_dropped_p_min", "sequence_alignment", "threads"});
  o.expression = j.value("expression", o.expression);
  if (j.contains("constraint_options")) {
    // Merged, so that {"objectness": {...}} does not silently drop app's 10 bins.
    if (!j.at("constraint_options").is_object()) {
      throw nlohmann::json::type_error::create(302, "global.constraint_options must be an object", &j);
    }
    o.constraint_options.merge_patch(j.at("constraint_options"));
  }
  // In place: a partial object overrides only what it names, keeping this step's defaults.
  if (j.contains("csg")) from_json(j.at("csg"), o.csg);
  if (j.contains("clustering")) from_json(j.at("clustering"), o.clustering);
  if (j.contains("models")) o.models = j.at("models").get<ModelOptions>();
  o.blocking_max_size_ratio = j.value("blocking_max_size_ratio", o.blocking_max_size_ratio);
  o.blocking_max_color_distance = j.value("blocking_max_color_distance", o.blocking_max_color_distance);
  o.blocking_near_distance = j.value("blocking_near_distance", o.blocking_near_distance);
  o.min_object_candidates = j.value("min_object_candidates", o.min_object_candidates);
  o.join_dropped_p_min = j.value("join_dropped_p_min", o.join_dropped_p_min);
  if (j.contains("sequence_alignment")) from_json(j.at("sequence_alignment"), o.sequence_alignment);
  o.threads = j.value("threads", o.threads);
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

void CompactPartialModel(PartialModel& p, const FeatureOptions& features) {
  ComputeMissingFeatures(p.descriptor, features);
  p.model = PointModel{};
  Candidate& d = p.descriptor;
  d.pixels = {};
  d.points_camera = {};
  d.points_world = {};
  d.colors = {};
}

namespace {

// The CSG node of one partial model: its descriptor's features (completed from its points where
// some are missing, see below), without the points. Constraints see node indices as ids.
Candidate NodeOf(const Candidate& d, size_t index) {
  Candidate node;
  node.id = index;
  node.frame_id = d.frame_id;
  node.sequence_id = d.sequence_id;
  node.timestamp = d.timestamp;
  node.frame_kept = d.frame_kept;
  node.pose = d.pose;
  node.objectness = d.objectness;
  return node;
}

bool HasPoints(const Candidate& d) { return !d.points_world.empty() || !d.points_camera.empty(); }

void CompleteFromPoints(const Candidate& d, const FeatureOptions& features, Candidate& node) {
  Candidate with_points = d;  // transient: only to fill in what is missing
  with_points.features = std::move(node.features);
  ComputeMissingFeatures(with_points, features);
  node.features = std::move(with_points.features);
}

// The pairs (a < b) of nodes with points whose world-frame boxes lie within `margin` of each
// other along every axis: a sweep over the boxes, grown by half the margin each, sorted by x.
std::vector<std::pair<uint32_t, uint32_t>> PairsWithinBoxMargin(const std::vector<Candidate>& nodes, double margin) {
  const size_t n = nodes.size();
  const Eigen::Vector3f half = Eigen::Vector3f::Constant(static_cast<float>(0.5 * margin));
  std::vector<Eigen::Vector3f> lo(n), hi(n);
  for (size_t i = 0; i < n; ++i) {
    lo[i] = nodes[i].features.bounds_lo - half;
    hi[i] = nodes[i].features.bounds_hi + half;
  }
  auto has_points = [&](uint32_t i) { return nodes[i].features.num_points > 0; };
  std::vector<uint32_t> by_x(n);
  std::iota(by_x.begin(), by_x.end(), 0u);
  std::stable_sort(by_x.begin(), by_x.end(), [&](uint32_t a, uint32_t b) { return lo[a].x() < lo[b].x(); });
  std::vector<std::pair<uint32_t, uint32_t>> pairs;
  for (size_t x = 0; x < n; ++x) {
    const uint32_t a = by_x[x];
    if (!has_points(a)) continue;
    for (size_t y = x + 1; y < n && lo[by_x[y]].x() <= hi[a].x(); ++y) {
      const uint32_t b = by_x[y];
      if (!has_points(b)) continue;
      if ((lo[a].array() > hi[b].array()).any() || (lo[b].array() > hi[a].array()).any()) continue;
      pairs.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  return pairs;
}

// Each node that failed Θglobal's node part (not in `graph`) joins the one cluster holding a
// node that Θ0 pairs it with and whose edge with it survives Θglobal's edge conjuncts as `csg`
// decides (its p_min: GlobalStepOptions::join_dropped_p_min); a node such edges tie to two
// clusters stays out. Clusters stay ascending and ordered by their smallest index.
void JoinDroppedPartialModels(const std::vector<Candidate>& nodes, const Csg& theta0, const Csg& graph,
                              const BoundExpression& theta, const CsgOptions& csg,
                              std::vector<std::vector<uint32_t>>& clusters, ConstraintCounters* counters) {
  const size_t n = nodes.size();
  std::vector<uint8_t> kept(n, 0);
  for (uint32_t i : graph.nodes) kept[i] = 1;
  std::vector<int64_t> cluster_of(n, -1);
  for (size_t c = 0; c < clusters.size(); ++c) {
    for (uint32_t i : clusters[c]) cluster_of[i] = static_cast<int64_t>(c);
  }
  const EdgeCascade cascade(theta.Conjuncts(), csg);
  // Per dropped node: the first two clusters it would join (a second one means it stays out).
  std::vector<std::array<int64_t, 2>> joins(n, {-1, -1});
  for (const CsgEdge& e : theta0.edges) {
    if (kept[e.a] == kept[e.b]) continue;
    const uint32_t dropped = kept[e.a] ? e.b : e.a;
    const int64_t cluster = cluster_of[kept[e.a] ? e.a : e.b];
    std::array<int64_t, 2>& j = joins[dropped];
    if (cluster < 0 || j[1] >= 0 || j[0] == cluster) continue;
    if (!cascade.Survives(nodes[e.a], nodes[e.b], counters)) continue;
    (j[0] < 0 ? j[0] : j[1]) = cluster;
  }
  bool joined = false;
  for (uint32_t d = 0; d < n; ++d) {
    if (joins[d][0] >= 0 && joins[d][1] < 0) {
      clusters[joins[d][0]].push_back(d);
      joined = true;
    }
  }
  if (!joined) return;
  for (std::vector<uint32_t>& cluster : clusters) std::sort(cluster.begin(), cluster.end());
  std::sort(clusters.begin(), clusters.end(),
            [](const std::vector<uint32_t>& x, const std::vector<uint32_t>& y) { return x.front() < y.front(); });
}

// Blocking, the object CSG and its clusters over `nodes` (one per partial model, in order).
absl::StatusOr<GlobalClustering> ClusterNodes(std::vector<Candidate> nodes,
                                              std::span<const PartialModel> partial_models,
                                              const BoundExpression& theta, const GlobalStepOptions& options) {
  GlobalClustering result;
  const size_t n = nodes.size();

  // Blocking: Θ0 of the object CSG. Two models are paired when alike (longest sides within the
  // size ratio, mean colours within the colour distance) or near (boxes within
  // blocking_near_distance).
  std::vector<float> longest(n);  // the nodes' geometry is complete (0 without points)
  for (size_t i = 0; i < n; ++i) longest[i] = nodes[i].features.extent[0];
  auto alike = [&](uint32_t a, uint32_t b) {
    return std::max(longest[a], longest[b]) <= std::min(longest[a], longest[b]) * options.blocking_max_size_ratio &&
           (nodes[a].features.mean_lab - nodes[b].features.mean_lab).norm() <= options.blocking_max_color_distance;
  };
  // Drift between visits: each sequence moves where its models lie on earlier alike ones.
  if (options.sequence_alignment.max_shift > 0.0) {
    const float voxel = options.Features().occupancy_voxel_size;
    StaticConstraint::Options static_options;
    if (options.constraint_options.contains("static")) {
      from_json(options.constraint_options["static"], static_options);
    }
    result.sequence_shifts = AlignSequences(nodes, voxel, static_options.tolerance_voxels,
                                            options.sequence_alignment, alike);
    for (const SequenceShift& shift : result.sequence_shifts) {
      for (Candidate& node : nodes) {
        if (node.sequence_id == shift.sequence_id) ShiftWorldFeatures(shift.cells, voxel, node.features);
      }
    }
  }
  // Boxes grown by half the margin each intersect: as PairsWithinBoxMargin decides it.
  auto boxes_within = [&](uint32_t a, uint32_t b, double margin) {
    const Eigen::Vector3f half = Eigen::Vector3f::Constant(static_cast<float>(0.5 * margin));
    const CandidateFeatures& fa = nodes[a].features;
    const CandidateFeatures& fb = nodes[b].features;
    return !(((fa.bounds_lo - half).array() > (fb.bounds_hi + half).array()).any() ||
             ((fb.bounds_lo - half).array() > (fa.bounds_hi + half).array()).any());
  };
  Csg theta0;
  theta0.num_candidates = n;
  theta0.nodes.resize(n);
  std::iota(theta0.nodes.begin(), theta0.nodes.end(), 0u);
  theta0.node_weights.assign(n, 1.0);
  ConstraintCounter& blocking = result.counters.edge["blocking"];
  const std::optional<double> reach = theta.EdgeReach();
  if (reach.has_value()) {
    // Θglobal is 0 for every pair further apart than its reach (Θstatic: nothing overlaps), so
    // only the pairs within reach are looked at: they grow with the crowding of a place and
    // the revisits of it, not with the square of the number of partial models. Same graph as
    // looking at every pair.
    // 0.1 mm of slack: float rounding of the boxes must not drop a pair that could pass.
    for (const auto& [a, b] : PairsWithinBoxMargin(nodes, *reach + 1e-4)) {
      ++blocking.evaluations;
      if (alike(a, b) || (options.blocking_near_distance >= 0.0 && boxes_within(a, b, options.blocking_near_distance))) {
        theta0.edges.push_back({a, b, 1.0});
      } else {
        ++blocking.rejections;
      }
    }
  } else {
    // Sorted by longest side, each model is paired only with the following ones up to the
    // size ratio, and of those only with the ones of similar colour.
    std::vector<uint32_t> by_size(n);
    std::iota(by_size.begin(), by_size.end(), 0u);
    std::stable_sort(by_size.begin(), by_size.end(),
                     [&](uint32_t a, uint32_t b) { return longest[a] < longest[b]; });
    for (size_t x = 0; x < n; ++x) {
      const uint32_t a = by_size[x];
      for (size_t y = x + 1; y < n; ++y) {
        const uint32_t b = by_size[y];
        if (longest[b] > longest[a] * options.blocking_max_size_ratio) break;
        ++blocking.evaluations;
        if (!alike(a, b)) {
          ++blocking.rejections;
          continue;
        }
        theta0.edges.push_back({std::min(a, b), std::max(a, b), 1.0});
      }
    }
    if (options.blocking_near_distance >= 0.0) {
      for (const auto& [a, b] : PairsWithinBoxMargin(nodes, options.blocking_near_distance)) {
        theta0.edges.push_back({a, b, 1.0});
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

  CsgOptions csg = options.csg;
  csg.threads = static_cast<int>(ResolveThreads(static_cast<unsigned>(options.threads)));
  // Components need only the edges that join something: the revisits of one place (whose pairs
  // grow with the square of the visits) are compared until they are connected, not pairwise.
  csg.skip_connected = options.clustering.method == "components";
  const Csg graph = BuildCsgCascade(nodes, theta0, theta, csg, &result.counters);
  result.csg_edges = graph.num_edges();
  // Partial models that fail Θglobal's node part are dropped, as Algorithm 2 drops nodes; those
  // whose edges tie them to one object with confidence join it afterwards.
  LROD_ASSIGN_OR_RETURN(std::vector<std::vector<uint32_t>> clusters,
                        ClusterCsg(graph, options.clustering));
  if (options.join_dropped_p_min < 1.0) {
    CsgOptions join = options.csg;
    join.p_min = options.join_dropped_p_min;
    JoinDroppedPartialModels(nodes, theta0, graph, theta, join, clusters, &result.counters);
  }
  for (std::vector<uint32_t>& cluster : clusters) {
    size_t candidates = 0;
    for (uint32_t i : cluster) candidates += partial_models[i].candidate_ids.size();
    if (candidates < static_cast<size_t>(options.min_object_candidates)) continue;
    result.clusters.push_back(std::move(cluster));
  }
  return result;
}

}  // namespace

absl::StatusOr<GlobalClustering> ClusterPartialModels(std::span<const PartialModel> partial_models,
                                                      const BoundExpression& theta,
                                                      const GlobalStepOptions& options) {
  const FeatureOptions features = options.Features();
  std::vector<Candidate> nodes(partial_models.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    const Candidate& d = partial_models[i].descriptor;
    nodes[i] = NodeOf(d, i);
    nodes[i].features = d.features;
    if (HasPoints(d)) CompleteFromPoints(d, features, nodes[i]);
  }
  return ClusterNodes(std::move(nodes), partial_models, theta, options);
}

absl::StatusOr<GlobalClustering> ClusterPartialModelsMovingFeatures(std::span<PartialModel> partial_models,
                                                                    const BoundExpression& theta,
                                                                    const GlobalStepOptions& options) {
  const FeatureOptions features = options.Features();
  std::vector<Candidate> nodes(partial_models.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    Candidate& d = partial_models[i].descriptor;
    nodes[i] = NodeOf(d, i);
    nodes[i].features = std::move(d.features);
    d.features = CandidateFeatures{};
    if (HasPoints(d)) CompleteFromPoints(d, features, nodes[i]);
  }
  return ClusterNodes(std::move(nodes), partial_models, theta, options);
}

ObjectModel ObjectOfMembers(std::span<const PartialModel* const> members) {
  ObjectModel object;
  for (const PartialModel* p : members) {
    object.partial_model_ids.push_back(p->id);
    object.candidate_ids.insert(object.candidate_ids.end(), p->candidate_ids.begin(), p->candidate_ids.end());
    object.sequence_ids.push_back(p->sequence_id);
    if (object.partial_model_ids.size() == 1) {
      object.first_seen = p->first_seen;
      object.last_seen = p->last_seen;
    }
    object.first_seen = std::min(object.first_seen, p->first_seen);
    object.last_seen = std::max(object.last_seen, p->last_seen);
  }
  std::sort(object.partial_model_ids.begin(), object.partial_model_ids.end());
  std::sort(object.candidate_ids.begin(), object.candidate_ids.end());
  std::sort(object.sequence_ids.begin(), object.sequence_ids.end());
  object.sequence_ids.erase(std::unique(object.sequence_ids.begin(), object.sequence_ids.end()),
                            object.sequence_ids.end());
  return object;
}

void SetObjectModel(PointModel model, ObjectModel& object) {
  object.model = std::move(model);
  CentroidAndExtent(object.model.points, &object.centroid, &object.size);
}

ObjectModel BuildObjectModel(std::span<const PartialModel* const> members, const GlobalStepOptions& options) {
  ObjectModel object = ObjectOfMembers(members);
  std::vector<const PointModel*> parts;
  for (const PartialModel* p : members) parts.push_back(&p->model);
  SetObjectModel(MergeModels(parts, options.models), object);
  return object;
}

absl::StatusOr<GlobalStepResult> RunGlobalStep(std::span<const PartialModel> partial_models,
                                               const BoundExpression& theta,
                                               const GlobalStepOptions& options) {
  LROD_ASSIGN_OR_RETURN(GlobalClustering clustering, ClusterPartialModels(partial_models, theta, options));
  GlobalStepResult result;
  result.counters = std::move(clustering.counters);
  result.csg_edges = clustering.csg_edges;
  result.objects.resize(clustering.clusters.size());
  ParallelFor(clustering.clusters.size(), static_cast<unsigned>(options.threads), [&](size_t k) {
    std::vector<const PartialModel*> members;
    for (uint32_t i : clustering.clusters[k]) members.push_back(&partial_models[i]);
    // Members of shifted sequences are merged where the shift put them (copies of their points).
    std::vector<PointModel> shifted;
    shifted.reserve(members.size());
    std::vector<const PointModel*> parts;
    for (const PartialModel* p : members) {
      const Eigen::Vector3f shift = ShiftOfSequence(clustering.sequence_shifts, p->sequence_id);
      if (shift.isZero()) {
        parts.push_back(&p->model);
        continue;
      }
      shifted.push_back(p->model);
      ShiftPoints(shift, shifted.back().points);
      parts.push_back(&shifted.back());
    }
    result.objects[k] = ObjectOfMembers(members);
    SetObjectModel(MergeModels(parts, options.models), result.objects[k]);
    result.objects[k].id = k + 1;
  });
  return result;
}

}  // namespace lrod::discovery
