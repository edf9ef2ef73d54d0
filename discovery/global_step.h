#pragma once
// The global step (paper §III steps 4-6, Eq. 8): the object CSG over the partial models of a
// job with Θglobal = size ∧ shape ∧ app ∧ shape3d, clustering, and one object model per
// cluster. Pairs are first limited by cheap blocking (size and colour), so the comparisons
// grow with the number of similar-looking partial models, not with its square.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "discovery/bound_expression.h"
#include "discovery/clustering.h"
#include "discovery/csg.h"
#include "discovery/local_step.h"
#include "discovery/models.h"
#include "discovery/sequence_alignment.h"

namespace lrod::discovery {

// The paper's Θglobal (Eq. 8) with Θstatic in front: partial models of one object from
// different visits occupy the same place in the world frame (the scene is static between
// visits), while look-alikes (twins on different counters) and neighbours do not. On the
// simulated kitchen (BENCHMARKS.md) size, shape, app and shape3d alone merged look-alikes and
// left revisits apart: no pair of different objects overlapped by more than 0.5, while most
// pairs of the same object did. An object moved between visits yields one object per place.
// Θobjectness in front drops partial models whose candidates were mostly patches cut out of
// larger surfaces (cabinet fronts, shelf boards): on the simulated kitchen and office, seeds
// 1-3, precision rose by 0.02-0.11 at the same recall in 5 of 6 runs (BENCHMARKS.md).
// `app & shape3d | static & static & static`: a partial model that lies almost wholly inside
// another joins it whatever its colours. It is a part seen alone (a plant's pot whose leaves
// were another segment, a bowl's wall) beside views of the whole, whose histograms differ.
// With p_min 0.5 and app near 0 it takes s > 0.79 of Θstatic; neighbours share only a
// boundary layer of cells. Precision rose in all six runs (BENCHMARKS.md, session 9). Squared
// (s > 0.71), a can half inside the model of a calendar above it that drifted and smeared in
// its sequence (0.56 of Θstatic) joined it, helped by app & shape3d at 0.29 (session 19).
inline constexpr char kDefaultGlobalExpression[] =
    "objectness & static & size & shape & (app & shape3d | static & static & static)";

struct GlobalStepOptions {
  // Θglobal. Default kDefaultGlobalExpression.
  std::string expression = kDefaultGlobalExpression;
  // Options of its constraints. Default: app on 10-bin histograms, shape3d on 3 mm FPFH (§VII-A);
  // static on 2 cm cells with 1 cell of tolerance (odometry drift between visits); size with
  // sigma 0.22 m instead of the local 0.20, so it keeps longest dimensions up to 0.56 m, not
  // 0.535: a partial model is a whole object where a candidate may be a part (a monitor's
  // screen joined to its foot, JoinHoveringParts), and the office's 0.46-0.54 m monitors lay on
  // the edge (BENCHMARKS.md, session 15). In JSON it is merged into these defaults (RFC 7396:
  // a constraint's fields override, null removes).
  nlohmann::json constraint_options = {{"app", {{"bins", 10}}},
                                       {"shape3d", {{"voxel_size", 0.003}}},
                                       {"size", {{"sigma", 0.22}}},
                                       {"static", {{"voxel_size", 0.02}, {"tolerance_voxels", 1}}}};
  // Default: p_min 0.5 with the each-factor rule, so that every conjunct must pass on its own
  // (the running product of five soft factors rejected a quarter of the same-object pairs that
  // each constraint accepted).
  CsgOptions csg = [] {
    CsgOptions o;
    o.cascade_rule = CsgOptions::CascadeRule::kEachFactor;
    return o;
  }();
  // Default: connected components. With Θstatic a component is one place; community detection
  // split one object's partial models (parts and visits) into several objects.
  ClusterOptions clustering = [] {
    ClusterOptions o;
    o.method = "components";
    return o;
  }();
  ModelOptions models;
  // Blocking: two partial models are compared only when their longest dimensions differ by at
  // most this factor. Default 1.5. Must be >= 1.
  double blocking_max_size_ratio = 1.5;
  // ... and their mean colours (CIE-LAB, OpenCV 8-bit scale) lie at most this far apart.
  // Default 60. Must be > 0.
  double blocking_max_color_distance = 60.0;
  // ... or, whatever their size and colour, when their world-frame bounding boxes grown by this
  // margin (metres) intersect: revisits of one place, and parts of one object seen from
  // different sides, which size and colour tell apart (Θstatic then decides). Found by a sweep
  // over the boxes sorted by x, so the pairs grow with the crowding of a place, not with the
  // square of the models. Default 0.05 (drift between visits plus a few centimetres); negative
  // disables it.
  double blocking_near_distance = 0.05;
  // Objects made of fewer candidates are not stored. Default 2. Must be >= 1.
  int min_object_candidates = 2;
  // A partial model that fails Θglobal's node part (a view of an object seen against clutter
  // scores a low objectness) still joins an object when some partial model of that object, and
  // of no other, is paired with it by the blocking and their edge survives Θglobal's edge
  // conjuncts at this p_min (under csg's cascade rule; the default each-factor rule asks every
  // conjunct to exceed it). It never joins two objects and never makes one. Default 0.9,
  // stricter than csg.p_min: at 0.5 the model of the simulated kitchen's calendar (seed 1)
  // took in a view of mostly background and failed candidate purity; at 0.9 office seed 5's
  // blue box is found through a third view of its front (BENCHMARKS.md, session 20). In
  // [0, 1]; 1 turns it off.
  double join_dropped_p_min = 0.9;
  // Before the object CSG, each sequence is shifted by the drift that lays its partial models
  // onto alike ones of earlier visits (AlignSequences, sequence_alignment.h), so that Θstatic
  // and the near-box blocking compare the revisits where they overlap. The stored partial
  // models are not moved. max_shift 0 turns it off.
  SequenceAlignmentOptions sequence_alignment;
  // Threads for the object CSG's edges and for building object models; 0 = every core. The
  // objects are the same for any count. Default 0. Must be >= 0.
  int threads = 0;

  // Also refuses an app bin count other than 6 or 10: the step's constraints read cached
  // descriptors (Features()), so that partial models can be clustered without their points.
  absl::Status Validate() const;
  // The descriptors the partial models need for this step: every one its constraints and its
  // blocking read (histogram at app's bin count, FPFH at shape3d's voxel size and
  // max_descriptors, occupancy at static's voxel size, colocated's trimmed box, geometry and
  // mean colour). With them cached, ClusterPartialModels never reads a point.
  FeatureOptions Features() const;
};
void to_json(nlohmann::json& j, const GlobalStepOptions& o);
void from_json(const nlohmann::json& j, GlobalStepOptions& o);

struct ObjectModel {
  uint64_t id = 0;  // 1-based, in the order of the clusters (by smallest partial model id)
  std::vector<uint64_t> partial_model_ids;  // ascending
  std::vector<uint64_t> candidate_ids;      // ascending
  std::vector<uint64_t> sequence_ids;       // ascending, distinct: the sightings
  double first_seen = 0.0;
  double last_seen = 0.0;
  PointModel model;                          // world frame
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  Eigen::Vector3f size = Eigen::Vector3f::Zero();  // axis-aligned extent in the world frame
};

struct GlobalStepResult {
  std::vector<ObjectModel> objects;
  ConstraintCounters counters;   // includes "blocking": pairs looked at, and how many passed
  size_t csg_edges = 0;
};

// The step in one call: ClusterPartialModels, then each cluster's object as BuildObjectModel
// builds it, from its members' points moved by their sequences' shifts (sequence_shifts).
absl::StatusOr<GlobalStepResult> RunGlobalStep(std::span<const PartialModel> partial_models,
                                               const BoundExpression& theta,
                                               const GlobalStepOptions& options);

// The step in two halves, so that a caller holding many partial models (the coordinator) keeps
// only their descriptors in memory and reads each cluster's points when its object is built.
struct GlobalClustering {
  // Indices into the partial models, ascending within a cluster; clusters ordered by their
  // smallest index; those with fewer than min_object_candidates candidates left out. Cluster k
  // becomes object k + 1.
  std::vector<std::vector<uint32_t>> clusters;
  ConstraintCounters counters;  // includes "blocking"
  // Edges of the object CSG. With "components" clustering, only the pairs compared before
  // their ends were connected (CsgOptions::skip_connected), not every pair that would pass.
  size_t csg_edges = 0;
  // The sequences that GlobalStepOptions::sequence_alignment shifted, ascending.
  std::vector<SequenceShift> sequence_shifts;
};
// The object CSG and its clusters. Reads the partial models' descriptor features and ids, never
// their points, when the descriptors hold what GlobalStepOptions::Features() asks for (see
// CompactPartialModel); a descriptor that lacks some is completed from its points. Partial
// models without points (features.num_points == 0) are not paired by the near-box blocking.
absl::StatusOr<GlobalClustering> ClusterPartialModels(std::span<const PartialModel> partial_models,
                                                      const BoundExpression& theta,
                                                      const GlobalStepOptions& options);
// ClusterPartialModels without a second copy of the descriptors: each descriptor's features are
// moved into the CSG's nodes and freed with them, so that afterwards every
// partial_models[i].descriptor.features is empty (ids, times, candidate ids and points stay).
// Same clusters and counters. For a caller that holds many descriptors and needs them no more.
absl::StatusOr<GlobalClustering> ClusterPartialModelsMovingFeatures(std::span<PartialModel> partial_models,
                                                                    const BoundExpression& theta,
                                                                    const GlobalStepOptions& options);
// The object of one cluster: ids, sightings and times of `members`, and their models aligned
// and merged (MergeModels). `members` must hold their points. The id is left 0.
ObjectModel BuildObjectModel(std::span<const PartialModel* const> members, const GlobalStepOptions& options);
// BuildObjectModel in parts, for a caller that merges the members' points one at a time
// (ModelMerger): the object without its model (ids, sightings, times; no point is read), and
// then its model, which also sets the centroid and size.
ObjectModel ObjectOfMembers(std::span<const PartialModel* const> members);
void SetObjectModel(PointModel model, ObjectModel& object);
// Completes p's descriptor with `features` (from its points), then drops every point, colour
// and pixel of it and of its model: what is left is what ClusterPartialModels reads.
void CompactPartialModel(PartialModel& p, const FeatureOptions& features);

// Centroid and axis-aligned world-frame extent of a point set.
void CentroidAndExtent(const std::vector<Eigen::Vector3f>& points, Eigen::Vector3f* centroid,
                       Eigen::Vector3f* size);

}  // namespace lrod::discovery
