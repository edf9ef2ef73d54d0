#pragma once
// A constraint expression with its names resolved to constraint instances: evaluates the node
// and edge parts of Θ = Θ1 ∘ Θ2 ∘ ... with the paper's algebra (Eqs. 3-5), independently on
// both parts: ¬p = 1 - p, p ∧ q = p q, p ∨ q = 1 - (1-p)(1-q); a constraint without a node
// (edge) part answers 1 there.

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "discovery/candidate.h"
#include "discovery/constraint.h"
#include "discovery/expression.h"
#include "discovery/registry.h"

namespace lrod::discovery {

// How often a constraint was evaluated and how often it passed (p > p_min) or failed. These
// are the figures behind the paper's Table II and its 190x, so every evaluation is counted.
struct ConstraintCounter {
  uint64_t evaluations = 0;
  uint64_t passes = 0;
  uint64_t rejections = 0;
  bool operator==(const ConstraintCounter&) const = default;
};

struct ConstraintCounters {
  std::map<std::string, ConstraintCounter> node;  // by constraint (or conjunct) text
  std::map<std::string, ConstraintCounter> edge;
  void Merge(const ConstraintCounters& other);
  // Evaluations of node and edge parts added up, per name.
  std::map<std::string, uint64_t> EvaluationsByName() const;
  nlohmann::json ToJson() const;
};

class BoundExpression {
 public:
  // Resolves every name (aliases expanded) against `registry` and builds each constraint from
  // options[name] (an object; missing means the defaults). An unknown name is INVALID_ARGUMENT
  // naming it, its column and the registered names.
  static absl::StatusOr<BoundExpression> Bind(const Expr& expr, const ConstraintRegistry& registry,
                                              const nlohmann::json& options = nlohmann::json::object());
  static absl::StatusOr<BoundExpression> Parse(std::string_view text,
                                               const ConstraintRegistry& registry,
                                               const nlohmann::json& options = nlohmann::json::object());

  // The expression after alias expansion.
  const Expr& expr() const { return *expr_; }
  std::string ToString() const { return discovery::ToString(*expr_); }

  bool has_node_part() const;
  bool has_edge_part() const;
  // Sum of the registered relative costs of the node (edge) parts it evaluates.
  double node_cost() const;
  double edge_cost() const;

  // Full evaluation of every constraint in the tree (Algorithm 1 semantics). When `counters`
  // is given, each primitive evaluated is counted under its name, as a pass when its own
  // probability exceeds p_min.
  double NodeProbability(const Candidate& h, double p_min, ConstraintCounters* counters) const;
  double EdgeProbability(const Candidate& hi, const Candidate& hj, double p_min,
                         ConstraintCounters* counters) const;

  // A distance beyond which (boxes of world-frame points further apart along some axis) the
  // edge probability is 0, from the constraints' EdgeReach: a conjunction has the smallest
  // reach of its conjuncts that have one (one conjunct at 0 makes the product 0), a
  // disjunction the largest when every disjunct has one; a negation has none.
  std::optional<double> EdgeReach() const;
  // The top-level conjuncts, each bound to the same constraint instances.
  std::vector<BoundExpression> Conjuncts() const;

  // Things about the expression a user probably did not mean, e.g. negating a constraint that
  // has no node part makes that part 0 and rejects every candidate.
  std::vector<std::string> Warnings() const;

  struct Node;  // internal tree, shared between copies and conjuncts

 private:
  BoundExpression(std::shared_ptr<const Expr> expr, std::shared_ptr<const Node> root)
      : expr_(std::move(expr)), root_(std::move(root)) {}
  std::shared_ptr<const Expr> expr_;
  std::shared_ptr<const Node> root_;
};

}  // namespace lrod::discovery
