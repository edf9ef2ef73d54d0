#pragma once
// The local step of one sequence (paper §III steps 2-3, Eq. 7): the CSG of its candidates from
// Θ0 = Θmotion ∧ Θseq with Algorithm 2 over the rest of Θlocal, clustering, and one partial
// model per cluster. Pure: candidates in (descriptors already computed), partial models out.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "discovery/bound_expression.h"
#include "discovery/candidate.h"
#include "discovery/clustering.h"
#include "discovery/csg.h"
#include "discovery/features.h"
#include "discovery/models.h"

namespace lrod::discovery {

// The paper's Θlocal (Eq. 7).
inline constexpr char kDefaultLocalExpression[] =
    "motion & seq & support & static & size & shape & app & shape3d";

struct LocalStepOptions {
  // Θlocal. Default kDefaultLocalExpression.
  std::string expression = kDefaultLocalExpression;
  // Options of the constraints it names, keyed by constraint name. Default {} (their defaults).
  nlohmann::json constraint_options = nlohmann::json::object();
  CsgOptions csg;              // p_min 0.5, running-product cascade, cheapest first
  ClusterOptions clustering;   // betweenness communities
  ModelOptions models;         // 3 mm voxel merge with ICP refinement
  // Clusters with fewer candidates make no partial model: an object is a pattern that recurs,
  // and a single sighting does not. Default 2. Must be >= 1.
  int min_cluster_size = 2;
  // Join a cluster that hovers above its support to the flat foot beneath it that holds it up
  // (internal::JoinHoveringParts): a monitor's screen and its base, a lamp's head and its foot,
  // whose neck or pole is too thin to be a candidate; and a handle to the body it arches over.
  // Before min_cluster_size. Default true.
  bool join_hovering_parts = true;
  // Drop a cluster that hovers flat at least 25 cm over its support (at most 3 cm tall along
  // up; see internal::JoinHoveringParts) and that nothing joins: a chair's seat on legs too thin
  // to be candidates, a piece of a shelf board the frames' planes missed. Default true.
  bool drop_hovering_flat_parts = true;

  absl::Status Validate() const;
};
void to_json(nlohmann::json& j, const LocalStepOptions& o);
void from_json(const nlohmann::json& j, LocalStepOptions& o);

// An object instance discovered inside one sequence.
struct PartialModel {
  uint64_t id = 0;           // (sequence_id << 16) | index within the sequence
  uint64_t sequence_id = 0;
  std::vector<uint64_t> candidate_ids;  // ascending
  double first_seen = 0.0;   // timestamps of its earliest and latest candidates
  double last_seen = 0.0;
  PointModel model;          // world frame (the sequence's odometry), coloured, 3 mm grid
  // The model as a candidate with the global step's descriptors (10-bin LAB, 3 mm FPFH,
  // geometry), so Θglobal's constraints can compare partial models.
  Candidate descriptor;
};

struct LocalStepResult {
  std::vector<PartialModel> partial_models;  // ordered by id
  ConstraintCounters counters;               // every constraint evaluation of this step
  size_t csg_nodes = 0;
  size_t csg_edges = 0;
  size_t clusters = 0;  // before min_cluster_size
  // Wall time of building the CSG (Algorithm 2: every constraint evaluation of the graph), the
  // part of the step that Θseq bounds and the paper's 190x speed-up over Θvisual measures. For
  // the stage table only: no result depends on it.
  double csg_seconds = 0.0;
};

namespace internal {
// Joins clusters of `candidates` (indices) that are parts of one object: held up by something
// too thin to be a candidate (a monitor's screen on its neck above its base, a lamp's head on
// its pole above its foot), or a wide top resting on its body (a plant's foliage on its pot).
//   - A cluster hovers when at least half its candidates stand on a horizontal support of their
//     frame (Θsupport's rule, SupportBase), the median height of their bases (5% quantile)
//     above it is at least 5 cm, and at most a tenth of those bases lie under 5 cm, of three or
//     more: a thing that touches a plane in some views stands on a board that the other views
//     missed (seen edge-on or from below), over what lies on the shelf beneath, and two views
//     may both have missed it.
//   - Along up, a cluster's bottom is the median of its candidates' 5% quantiles, its top that
//     of their 95% quantiles; its radius the 90% quantile of its points' distances across up
//     from its centre.
//   - A hovering cluster joins the body beneath it: a cluster that does not hover, taller than
//     3 cm, whose top lies 1.5-5 cm below the hovering one's bottom, within whose radius the
//     hovering one's centre lies, no narrower than it, seen in at least half the frames of the
//     one of the two seen in fewer; of several, the nearest below. A kettle's handle bar on a
//     post too thin to be a candidate.
//   - Else a hovering cluster taller than 3 cm is the top of a body it rests on, and joins
//     it: a cluster that does not hover, taller than 3 cm, narrower than it, whose top lies
//     0-8 cm below its bottom, within whose radius its centre lies, seen in at least half
//     the frames of the one of the two seen in fewer; of several, the nearest below. A plant's
//     foliage on its pot: seen from above, the foliage's underside is hidden.
//   - Else a hovering cluster taller than 3 cm joins the foot beneath it: a cluster at most 3 cm
//     tall whose top lies 2-50 cm below the hovering one's bottom, within whose radius the
//     hovering one's centre lies, seen in at least half the frames of the one of the two seen
//     in fewer; of several, the nearest below. Both need two candidates.
//   - Two flat clusters (at most 3 cm tall) raised 3-10 cm over their supports (the median of
//     their bases, counted as for hovering), at most a quarter of whose bases lie under 3 cm,
//     whose footprints across up (discs of their radii) and heights along it come within 1 cm
//     of each other, seen in at least half the frames of the one seen in fewer, join: faces of
//     one body whose sides were no candidates (a tape dispenser's base top beside the roll on
//     it). Both need two candidates.
// A thing resting on a wider one (a mug on a book) stays apart; any other hovering
// flat piece is a shelf board the frame's planes missed or furniture, and what stands under a
// missed board is seldom flat. Up is the mean normal of the candidates' horizontal supports in
// the world frame; none, no joining. Each joined cluster is sorted and takes the place of its
// first part.
// With `drop_flat`, a hovering cluster at most 3 cm tall whose bases lie at least 25 cm over
// their supports (median) and that joins nothing is left out of the result (a chair's seat, a
// piece of a missed board): a flat thing lying on a board touches it in more than a tenth of
// its views, and then does not hover; lower, a flat piece may be a box's top face alone.
struct HoveringRules {
  bool join = true;        // join parts as above
  bool drop_flat = false;  // leave out what hovers flat and joins nothing
};
std::vector<std::vector<uint32_t>> JoinHoveringParts(std::span<const Candidate> candidates,
                                                     std::vector<std::vector<uint32_t>> clusters,
                                                     HoveringRules rules = {});
}  // namespace internal

// Runs the local step on `candidates` (all of one sequence, or any set when Θ has no `seq`).
// `theta` is Θlocal bound with the options' constraint options; `global_features` says which
// descriptors to compute on each partial model for the global step.
absl::StatusOr<LocalStepResult> RunLocalStep(std::span<const Candidate> candidates,
                                             const BoundExpression& theta,
                                             const LocalStepOptions& options,
                                             const FeatureOptions& global_features);

}  // namespace lrod::discovery
