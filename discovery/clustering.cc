#include "discovery/clustering.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include <igraph/igraph.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/status_macros.h"
#include "discovery/disjoint_sets.h"

namespace lrod::discovery {
namespace {

// igraph objects owned by C++ scopes: destroyed on every path, error paths included. Our
// objects never go on igraph's own "finally" stack.
template <typename T, void (*Destroy)(T*)>
class Owned {
 public:
  Owned() = default;
  Owned(const Owned&) = delete;
  Owned& operator=(const Owned&) = delete;
  ~Owned() {
    if (live_) Destroy(&value_);
  }
  T* get() { return &value_; }
  const T* get() const { return &value_; }
  // Call with the result of the igraph init function that filled get().
  igraph_error_t Adopt(igraph_error_t code) {
    live_ = (code == IGRAPH_SUCCESS);
    return code;
  }

 private:
  T value_{};
  bool live_ = false;
};
using OwnedGraph = Owned<igraph_t, igraph_destroy>;
using OwnedIntVector = Owned<igraph_vector_int_t, igraph_vector_int_destroy>;
using OwnedRealVector = Owned<igraph_vector_t, igraph_vector_destroy>;
using OwnedIntMatrix = Owned<igraph_matrix_int_t, igraph_matrix_int_destroy>;

// Holds IgraphMutex for the scope and makes igraph errors return codes (its default handler
// aborts the process) and warnings silent; restores the previous handlers on exit.
class IgraphScope {
 public:
  IgraphScope() : lock_(IgraphMutex()) {
    previous_error_ = igraph_set_error_handler(igraph_error_handler_ignore);
    previous_warning_ = igraph_set_warning_handler(igraph_warning_handler_ignore);
  }
  ~IgraphScope() {
    igraph_set_warning_handler(previous_warning_);
    igraph_set_error_handler(previous_error_);
  }
  IgraphScope(const IgraphScope&) = delete;
  IgraphScope& operator=(const IgraphScope&) = delete;

 private:
  std::lock_guard<std::mutex> lock_;
  igraph_error_handler_t* previous_error_ = nullptr;
  igraph_warning_handler_t* previous_warning_ = nullptr;
};

absl::Status IgraphStatus(igraph_error_t code, const char* what) {
  if (code == IGRAPH_SUCCESS) return absl::OkStatus();
  return absl::InternalError(absl::StrCat("igraph ", what, " failed: ", igraph_strerror(code)));
}
#define LROD_IGRAPH(call, what) LROD_RETURN_IF_ERROR(IgraphStatus((call), what))

// One connected component in local ids 0..n-1; edges sorted, so the result depends only on the
// component's content, never on the order the CSG listed its edges.
struct LocalGraph {
  igraph_integer_t num_nodes = 0;
  std::vector<igraph_integer_t> ends;  // a0 b0 a1 b1 ...
  std::vector<double> weights;         // similarity, one per edge
};

struct Detection {
  std::vector<igraph_integer_t> membership;  // community per local node
  double modularity = 0.0;                   // with the similarity weights
};

std::vector<igraph_integer_t> ToStd(const igraph_vector_int_t& v) {
  return std::vector<igraph_integer_t>(VECTOR(v), VECTOR(v) + igraph_vector_int_size(&v));
}

// Girvan-Newman with distances 1/w, dendrogram cut at the highest similarity-weighted modularity.
absl::Status Betweenness(const igraph_t& g, const igraph_vector_t& similarity,
                         const LocalGraph& local, const ClusterOptions& options, Detection* out) {
  std::vector<double> distance(local.weights.size());
  for (size_t e = 0; e < distance.size(); ++e) distance[e] = 1.0 / local.weights[e];
  igraph_vector_t distance_view;
  igraph_vector_view(&distance_view, distance.data(),
                     static_cast<igraph_integer_t>(distance.size()));

  OwnedIntMatrix merges;
  LROD_IGRAPH(merges.Adopt(igraph_matrix_int_init(merges.get(), 0, 0)), "matrix init");
  LROD_IGRAPH(igraph_community_edge_betweenness(&g, /*result=*/nullptr,
                                                /*edge_betweenness=*/nullptr, merges.get(),
                                                /*bridges=*/nullptr, /*modularity=*/nullptr,
                                                /*membership=*/nullptr, /*directed=*/false,
                                                &distance_view),
              "community_edge_betweenness");

  OwnedIntVector membership;
  LROD_IGRAPH(membership.Adopt(igraph_vector_int_init(membership.get(), 0)), "vector init");
  const igraph_integer_t num_merges = igraph_matrix_int_nrow(merges.get());
  std::vector<double> q(static_cast<size_t>(num_merges) + 1);
  for (igraph_integer_t steps = 0; steps <= num_merges; ++steps) {
    LROD_IGRAPH(igraph_community_to_membership(merges.get(), local.num_nodes, steps,
                                               membership.get(), /*csize=*/nullptr),
                "community_to_membership");
    LROD_IGRAPH(igraph_modularity(&g, membership.get(), &similarity, options.resolution,
                                  /*directed=*/false, &q[steps]),
                "modularity");
  }
  // Highest modularity; among (numerically) equal ones the most merged, i.e. fewest clusters.
  const double best = *std::max_element(q.begin(), q.end());
  const double tolerance = 1e-12 * std::max(1.0, std::abs(best));
  igraph_integer_t chosen = num_merges;
  while (q[chosen] < best - tolerance) --chosen;
  LROD_IGRAPH(igraph_community_to_membership(merges.get(), local.num_nodes, chosen,
                                             membership.get(), nullptr),
              "community_to_membership");
  out->modularity = q[chosen];
  out->membership = ToStd(*membership.get());
  return absl::OkStatus();
}

absl::Status Louvain(const igraph_t& g, const igraph_vector_t& similarity,
                     const ClusterOptions& options, Detection* out) {
  OwnedIntVector membership;
  LROD_IGRAPH(membership.Adopt(igraph_vector_int_init(membership.get(), 0)), "vector init");
  LROD_IGRAPH(igraph_community_multilevel(&g, &similarity, options.resolution, membership.get(),
                                          /*memberships=*/nullptr, /*modularity=*/nullptr),
              "community_multilevel");
  LROD_IGRAPH(igraph_modularity(&g, membership.get(), &similarity, options.resolution, false,
                                &out->modularity),
              "modularity");
  out->membership = ToStd(*membership.get());
  return absl::OkStatus();
}

// Leiden's quality is CPM unless node weights are the weighted degrees and the resolution is
// divided by 2W; then it is exactly modularity with that resolution.
absl::Status Leiden(const igraph_t& g, const igraph_vector_t& similarity, const LocalGraph& local,
                    const ClusterOptions& options, Detection* out) {
  std::vector<double> strength(static_cast<size_t>(local.num_nodes), 0.0);
  double total = 0.0;
  for (size_t e = 0; e < local.weights.size(); ++e) {
    strength[local.ends[2 * e]] += local.weights[e];
    strength[local.ends[2 * e + 1]] += local.weights[e];
    total += local.weights[e];
  }
  igraph_vector_t strength_view;
  igraph_vector_view(&strength_view, strength.data(),
                     static_cast<igraph_integer_t>(strength.size()));
  OwnedIntVector membership;
  LROD_IGRAPH(membership.Adopt(igraph_vector_int_init(membership.get(), 0)), "vector init");
  igraph_integer_t num_clusters = 0;
  igraph_real_t quality = 0.0;
  LROD_IGRAPH(igraph_community_leiden(&g, &similarity, &strength_view,
                                      options.resolution / (2.0 * total), /*beta=*/0.01,
                                      /*start=*/false, /*n_iterations=*/-1, membership.get(),
                                      &num_clusters, &quality),
              "community_leiden");
  LROD_IGRAPH(igraph_modularity(&g, membership.get(), &similarity, options.resolution, false,
                                &out->modularity),
              "modularity");
  out->membership = ToStd(*membership.get());
  return absl::OkStatus();
}

absl::StatusOr<Detection> DetectCommunities(const LocalGraph& local,
                                            const ClusterOptions& options) {
  IgraphScope scope;  // everything below touches igraph's global state
  igraph_vector_int_t ends_view;
  igraph_vector_int_view(&ends_view, local.ends.data(),
                         static_cast<igraph_integer_t>(local.ends.size()));
  igraph_vector_t similarity;
  igraph_vector_view(&similarity, local.weights.data(),
                     static_cast<igraph_integer_t>(local.weights.size()));
  OwnedGraph g;
  LROD_IGRAPH(g.Adopt(igraph_create(g.get(), &ends_view, local.num_nodes, IGRAPH_UNDIRECTED)),
              "create");
  LROD_IGRAPH(igraph_rng_seed(igraph_rng_default(), static_cast<igraph_uint_t>(options.seed)),
              "rng_seed");
  Detection detection;
  // Girvan-Newman costs O(E^2 V): a component past the limit goes to Leiden instead.
  const bool too_big_for_betweenness =
      options.max_betweenness_edges > 0 &&
      local.weights.size() > static_cast<size_t>(options.max_betweenness_edges);
  if (options.method == "betweenness" && too_big_for_betweenness) {
    LROD_RETURN_IF_ERROR(Leiden(*g.get(), similarity, local, options, &detection));
  } else if (options.method == "betweenness") {
    LROD_RETURN_IF_ERROR(Betweenness(*g.get(), similarity, local, options, &detection));
  } else if (options.method == "louvain") {
    LROD_RETURN_IF_ERROR(Louvain(*g.get(), similarity, options, &detection));
  } else if (options.method == "leiden") {
    LROD_RETURN_IF_ERROR(Leiden(*g.get(), similarity, local, options, &detection));
  } else {
    return absl::InternalError(absl::StrCat("no community detection for method ", options.method));
  }
  if (detection.membership.size() != static_cast<size_t>(local.num_nodes)) {
    return absl::InternalError("igraph returned a membership of the wrong size");
  }
  return detection;
}

// Union-find over positions in the sorted node list.

}  // namespace

std::mutex& IgraphMutex() {
  static std::mutex mutex;
  return mutex;
}

const std::vector<std::string>& ClusterMethodNames() {
  static const std::vector<std::string> names = {"betweenness", "louvain", "leiden", "components"};
  return names;
}

absl::Status ClusterOptions::Validate() const {
  const auto& names = ClusterMethodNames();
  if (std::find(names.begin(), names.end(), method) == names.end()) {
    return absl::InvalidArgumentError(absl::StrCat("cluster.method must be one of ",
                                                   absl::StrJoin(names, ", "), "; got '", method,
                                                   "'"));
  }
  if (min_split_size < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("cluster.min_split_size must be >= 1, got ", min_split_size));
  }
  if (max_betweenness_edges < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cluster.max_betweenness_edges must be >= 0 (0 = no limit), got ", max_betweenness_edges));
  }
  if (!(std::isfinite(resolution) && resolution > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("cluster.resolution must be finite and > 0, got ", resolution));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const ClusterOptions& o) {
  j = {{"method", o.method},
       {"min_split_size", o.min_split_size},
       {"max_betweenness_edges", o.max_betweenness_edges},
       {"resolution", o.resolution},
       {"seed", o.seed}};
}

void from_json(const nlohmann::json& j, ClusterOptions& o) {
  o.method = j.value("method", o.method);
  o.min_split_size = j.value("min_split_size", o.min_split_size);
  o.max_betweenness_edges = j.value("max_betweenness_edges", o.max_betweenness_edges);
  o.resolution = j.value("resolution", o.resolution);
  o.seed = j.value("seed", o.seed);
}

absl::StatusOr<std::vector<std::vector<uint32_t>>> ClusterCsg(const Csg& graph,
                                                              const ClusterOptions& options,
                                                              ClusterStats* stats) {
  LROD_RETURN_IF_ERROR(options.Validate());
  std::vector<uint32_t> nodes = graph.nodes;
  std::sort(nodes.begin(), nodes.end());
  if (std::adjacent_find(nodes.begin(), nodes.end()) != nodes.end()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "csg node ", *std::adjacent_find(nodes.begin(), nodes.end()), " is listed twice"));
  }
  auto position = [&nodes](uint32_t id) -> int64_t {
    auto it = std::lower_bound(nodes.begin(), nodes.end(), id);
    return (it != nodes.end() && *it == id) ? it - nodes.begin() : -1;
  };

  // Edges in positions, checked; then connected components.
  struct Edge {
    uint32_t a, b;
    double weight;
  };
  std::vector<Edge> edges;
  edges.reserve(graph.edges.size());
  DisjointSets sets(nodes.size());
  for (const CsgEdge& e : graph.edges) {
    const int64_t a = position(e.a), b = position(e.b);
    if (a < 0 || b < 0 || a == b) {
      return absl::InvalidArgumentError(absl::StrCat("csg edge (", e.a, ", ", e.b,
                                                     ") must join two different nodes"));
    }
    if (!(std::isfinite(e.weight) && e.weight > 0.0)) {
      return absl::InvalidArgumentError(absl::StrCat("csg edge (", e.a, ", ", e.b,
                                                     ") has weight ", e.weight,
                                                     "; weights must be finite and > 0"));
    }
    edges.push_back({static_cast<uint32_t>(std::min(a, b)), static_cast<uint32_t>(std::max(a, b)),
                     e.weight});
    sets.Union(static_cast<uint32_t>(a), static_cast<uint32_t>(b));
  }

  // Components ordered by smallest member; members ascending; local id = rank in component.
  std::vector<uint32_t> component_of(nodes.size());
  std::vector<uint32_t> local_id(nodes.size());
  std::vector<std::vector<uint32_t>> members;  // positions
  std::vector<int64_t> component_of_root(nodes.size(), -1);
  for (uint32_t p = 0; p < nodes.size(); ++p) {
    const uint32_t root = sets.Find(p);
    if (component_of_root[root] < 0) {
      component_of_root[root] = static_cast<int64_t>(members.size());
      members.emplace_back();
    }
    component_of[p] = static_cast<uint32_t>(component_of_root[root]);
    local_id[p] = static_cast<uint32_t>(members[component_of[p]].size());
    members[component_of[p]].push_back(p);
  }

  ClusterStats local_stats;
  local_stats.components = members.size();
  const size_t split_size =
      static_cast<size_t>(std::max(options.min_split_size, 2));  // singletons have nothing to split
  const bool detect = options.method != "components";

  // Edges of each component that will be detected, in local ids.
  std::vector<std::vector<Edge>> component_edges(members.size());
  if (detect) {
    for (const Edge& e : edges) {
      const uint32_t c = component_of[e.a];
      if (members[c].size() < split_size) continue;
      component_edges[c].push_back({local_id[e.a], local_id[e.b], e.weight});
    }
  }

  std::vector<std::vector<uint32_t>> clusters;
  for (size_t c = 0; c < members.size(); ++c) {
    auto to_ids = [&nodes](const std::vector<uint32_t>& positions) {
      std::vector<uint32_t> ids;
      ids.reserve(positions.size());
      for (uint32_t p : positions) ids.push_back(nodes[p]);
      return ids;
    };
    if (!detect || members[c].size() < split_size) {
      clusters.push_back(to_ids(members[c]));
      continue;
    }
    std::vector<Edge>& ce = component_edges[c];
    std::sort(ce.begin(), ce.end(), [](const Edge& x, const Edge& y) {
      if (x.a != y.a) return x.a < y.a;
      if (x.b != y.b) return x.b < y.b;
      return x.weight < y.weight;
    });
    LocalGraph local;
    local.num_nodes = static_cast<igraph_integer_t>(members[c].size());
    local.ends.reserve(2 * ce.size());
    local.weights.reserve(ce.size());
    for (const Edge& e : ce) {
      local.ends.push_back(e.a);
      local.ends.push_back(e.b);
      local.weights.push_back(e.weight);
    }
    LROD_ASSIGN_OR_RETURN(Detection detection, DetectCommunities(local, options));
    ++local_stats.components_detected;
    local_stats.modularity_sum += detection.modularity;
    // Communities in order of their smallest local id; members stay ascending.
    std::vector<int64_t> cluster_of_label(members[c].size(), -1);
    for (uint32_t l = 0; l < members[c].size(); ++l) {
      const igraph_integer_t label = detection.membership[l];
      if (label < 0 || label >= static_cast<igraph_integer_t>(members[c].size())) {
        return absl::InternalError(absl::StrCat("igraph returned community label ", label));
      }
      if (cluster_of_label[label] < 0) {
        cluster_of_label[label] = static_cast<int64_t>(clusters.size());
        clusters.emplace_back();
      }
      clusters[cluster_of_label[label]].push_back(nodes[members[c][l]]);
    }
  }
  std::sort(clusters.begin(), clusters.end(),
            [](const auto& x, const auto& y) { return x.front() < y.front(); });
  local_stats.clusters = clusters.size();
  if (stats != nullptr) *stats = local_stats;
  return clusters;
}

}  // namespace lrod::discovery
