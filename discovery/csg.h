#pragma once
// Constrained Similarity Graphs (paper §IV-C). G_Θ = (E_Θ, V_Θ): every node satisfies Θn,
// every edge Θe, node weights w(h) = P_Θn(h), edge weights w(hi, hj) = P_Θe(hi, hj).
//
// BuildCsg is Algorithm 1 (any expression). BuildCsgCascade is Algorithm 2: a conjunctive
// expression evaluated on the nodes and edges of a Θ0 graph, one conjunct at a time, cheapest
// first, stopping at the first failure. SequenceGraph builds the Θ0 = Θmotion ∧ Θseq graph
// from sequence ids without comparing pairs across sequences. BuildCsgPlanned picks the
// cheapest exact plan for an expression.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "discovery/bound_expression.h"
#include "discovery/candidate.h"

namespace lrod::discovery {

struct CsgOptions {
  // p_min of Algorithms 1 and 2: a node or edge is kept when its probability exceeds it.
  // Default 0.5 (the paper's "normal conditions"). Must lie in [0, 1).
  double p_min = 0.5;

  // How Algorithm 2 decides that a node or edge failed.
  enum class CascadeRule {
    // Reject as soon as the running product of the conjuncts' probabilities drops to p_min or
    // below. The product only falls, so stopping there is exact: the graph equals Algorithm
    // 1's on the same conjunction. Default.
    kRunningProduct,
    // The paper's listing read literally: reject when one conjunct's own probability is at or
    // below p_min; weights are still the products. Equals Algorithm 1 for hard constraints.
    kEachFactor,
  };
  CascadeRule cascade_rule = CascadeRule::kRunningProduct;

  // Order of the conjuncts in Algorithm 2. Default kCheapestFirst: ascending registered cost,
  // ties kept in the written order (write the most selective first).
  enum class CascadeOrder { kCheapestFirst, kAsWritten };
  CascadeOrder cascade_order = CascadeOrder::kCheapestFirst;

  // Threads evaluating Algorithm 2's edges: Θ0's edges are cut into contiguous chunks and the
  // results joined in order, so the graph and the counters are the same for any count. Default
  // 1 (the local step runs sequences in parallel instead; the global step sets it from
  // GlobalStepOptions::threads). Must be >= 1. Not part of the JSON form: it never changes a
  // result.
  int threads = 1;

  // Skip an edge of Θ0 whose ends are already connected by edges kept before it: the graph then
  // has the same connected components (and nodes) as the full one, but only the edges that
  // joined something, and the constraints are not evaluated on the skipped pairs. Θ0's edges
  // are taken in order, in chunks of a fixed size (an edge is skipped when its ends are
  // connected by the earlier chunks), so the result does not depend on `threads`. Only for
  // connected-components clustering (the global step sets it for its "components" method).
  // Default false. Not part of the JSON form.
  bool skip_connected = false;

  absl::Status Validate() const;
};
void to_json(nlohmann::json& j, const CsgOptions& o);
void from_json(const nlohmann::json& j, CsgOptions& o);

struct CsgEdge {
  uint32_t a = 0;  // index into the candidate list, a < b
  uint32_t b = 0;
  double weight = 1.0;
  bool operator==(const CsgEdge&) const = default;
};

struct Csg {
  size_t num_candidates = 0;          // size of the candidate list the indices refer to
  std::vector<uint32_t> nodes;        // ascending candidate indices
  std::vector<double> node_weights;   // parallel to nodes
  std::vector<CsgEdge> edges;         // ascending (a, b); both ends are nodes

  // The complete graph on all candidates, weights 1 (Θ0 of an unconstrained stream).
  static Csg Complete(size_t num_candidates);
  size_t num_nodes() const { return nodes.size(); }
  size_t num_edges() const { return edges.size(); }
};

// Algorithm 1: nodes with P_Θn > p_min, then every pair of kept nodes with P_Θe > p_min.
Csg BuildCsg(std::span<const Candidate> candidates, const BoundExpression& theta,
             const CsgOptions& options, ConstraintCounters* counters);

// Algorithm 2: starts from `theta0` and applies the conjuncts of `rest` (node conjuncts on the
// nodes, then edge conjuncts on the surviving edges) in the order CsgOptions gives, stopping at
// the first failure. Counters are kept per conjunct (its text, e.g. "app" or "tables | planar").
Csg BuildCsgCascade(std::span<const Candidate> candidates, const Csg& theta0,
                    std::span<const BoundExpression> conjuncts, const CsgOptions& options,
                    ConstraintCounters* counters);
// The same with `rest.Conjuncts()`.
Csg BuildCsgCascade(std::span<const Candidate> candidates, const Csg& theta0,
                    const BoundExpression& rest, const CsgOptions& options,
                    ConstraintCounters* counters);
// Algorithm 2 from the complete graph on `candidates`, which is never materialised: edges are
// enumerated among the nodes that survive the node conjuncts.
Csg BuildCsgCascadeFromComplete(std::span<const Candidate> candidates,
                                std::span<const BoundExpression> conjuncts,
                                const CsgOptions& options, ConstraintCounters* counters);

// Lines 10-17 of Algorithm 2 for pairs outside a graph: the edge parts of `conjuncts` in the
// options' order, each decision taken and counted as BuildCsgCascade takes and counts it.
class EdgeCascade {
 public:
  EdgeCascade(std::span<const BoundExpression> conjuncts, const CsgOptions& options);
  // Whether the edge between a and b survives every conjunct.
  bool Survives(const Candidate& a, const Candidate& b, ConstraintCounters* counters) const;

 private:
  struct Term {
    BoundExpression expr;
    std::string label;
  };
  std::vector<Term> terms_;
  CsgOptions options_;
};

// Θ0 = Θmotion ∧ Θseq without pairwise evaluation: nodes are the candidates whose frame the
// motion filter kept; edges join every two nodes with the same sequence id. Counts `motion` once
// per candidate and `seq` once per pair inside a sequence.
Csg SequenceGraph(std::span<const Candidate> candidates, ConstraintCounters* counters);

// Builds G_Θ for any expression: when Θ is a conjunction containing `motion` and `seq`, Θ0 is
// SequenceGraph and the other conjuncts cascade; another conjunction cascades from the (implicit)
// complete graph; anything else uses Algorithm 1.
Csg BuildCsgPlanned(std::span<const Candidate> candidates, const BoundExpression& theta,
                    const CsgOptions& options,
                    ConstraintCounters* counters);

}  // namespace lrod::discovery
