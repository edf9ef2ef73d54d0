#include "discovery/local_step.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"

namespace lrod::discovery {

absl::Status LocalStepOptions::Validate() const {
  if (expression.empty()) return absl::InvalidArgumentError("local.expression is empty");
  if (!constraint_options.is_object()) {
    return absl::InvalidArgumentError("local.constraint_options must be an object keyed by constraint name");
  }
  if (min_cluster_size < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("local.min_cluster_size must be >= 1, got ", min_cluster_size));
  }
  LROD_RETURN_IF_ERROR(csg.Validate());
  LROD_RETURN_IF_ERROR(clustering.Validate());
  return models.Validate();
}

void to_json(nlohmann::json& j, const LocalStepOptions& o) {
  j = {{"expression", o.expression},
       {"constraint_options", o.constraint_options},
       {"csg", o.csg},
       {"clustering", o.clustering},
       {"models", o.models},
       {"min_cluster_size", o.min_cluster_size}};
}

void from_json(const nlohmann::json& j, LocalStepOptions& o) {
  o.expression = j.value("expression", o.expression);
  if (j.contains("constraint_options")) o.constraint_options = j.at("constraint_options");
  if (j.contains("csg")) o.csg = j.at("csg").get<CsgOptions>();
  if (j.contains("clustering")) o.clustering = j.at("clustering").get<ClusterOptions>();
  if (j.contains("models")) o.models = j.at("models").get<ModelOptions>();
  o.min_cluster_size = j.value("min_cluster_size", o.min_cluster_size);
}

absl::StatusOr<LocalStepResult> RunLocalStep(std::span<const Candidate> candidates,
                                             const BoundExpression& theta,
                                             const LocalStepOptions& options,
                                             const FeatureOptions& global_features) {
  LocalStepResult result;
  const Csg graph = BuildCsgPlanned(candidates, theta, options.csg, &result.counters);
  result.csg_nodes = graph.num_nodes();
  result.csg_edges = graph.num_edges();
  LROD_ASSIGN_OR_RETURN(std::vector<std::vector<uint32_t>> clusters,
                        ClusterCsg(graph, options.clustering));
  result.clusters = clusters.size();

  uint64_t index = 0;
  for (const std::vector<uint32_t>& cluster : clusters) {
    if (static_cast<int>(cluster.size()) < options.min_cluster_size) continue;
    std::vector<const Candidate*> members;
    members.reserve(cluster.size());
    for (uint32_t i : cluster) members.push_back(&candidates[i]);
    PartialModel pm;
    pm.sequence_id = members.front()->sequence_id;
    pm.id = (pm.sequence_id << 16) | index++;
    pm.first_seen = members.front()->timestamp;
    pm.last_seen = members.front()->timestamp;
    for (const Candidate* c : members) {
      pm.candidate_ids.push_back(c->id);
      pm.first_seen = std::min(pm.first_seen, c->timestamp);
      pm.last_seen = std::max(pm.last_seen, c->timestamp);
    }
    std::sort(pm.candidate_ids.begin(), pm.candidate_ids.end());
    pm.model = MergeCandidates(members, options.models);
    if (pm.model.empty()) continue;
    pm.descriptor = ModelAsCandidate(pm.model, pm.id);
    pm.descriptor.sequence_id = pm.sequence_id;
    pm.descriptor.timestamp = pm.first_seen;
    // A partial model's objectness is its candidates' mean (Θobjectness in the global step).
    double objectness = 0.0;
    for (const Candidate* c : members) objectness += c->objectness;
    pm.descriptor.objectness = static_cast<float>(objectness / static_cast<double>(members.size()));
    ComputeFeatures(pm.descriptor, global_features);
    result.partial_models.push_back(std::move(pm));
  }
  return result;
}

}  // namespace lrod::discovery
