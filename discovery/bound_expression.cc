#include "discovery/bound_expression.h"

#include "absl/strings/str_cat.h"

namespace lrod::discovery {

struct BoundExpression::Node {
  Expr::Op op = Expr::Op::kName;
  std::string name;
  std::shared_ptr<const Constraint> constraint;  // kName only
  ConstraintKind kind = ConstraintKind::kNode;   // kName only
  double cost = 0.0;                             // kName only
  std::vector<std::shared_ptr<const Node>> children;
  const Expr* expr = nullptr;  // the matching node of the (expanded) expression
};

namespace {

using Node = BoundExpression::Node;

// Replaces alias names by their parsed expressions (recursively, with a depth limit against
// aliases that name each other).
absl::StatusOr<Expr> ExpandAliases(const Expr& e, const ConstraintRegistry& registry, int depth) {
  if (depth > 16) {
    return absl::InvalidArgumentError("constraint aliases nest more than 16 deep (a cycle?)");
  }
  if (e.op == Expr::Op::kName) {
    if (registry.Find(e.name) != nullptr) return e;
    if (const ConstraintAlias* alias = registry.FindAlias(e.name)) {
      auto parsed = ParseExpression(alias->expression);
      if (!parsed.ok()) {
        return absl::InternalError(absl::StrCat("alias '", alias->name, "' is malformed: ",
                                                parsed.status().message()));
      }
      return ExpandAliases(*parsed, registry, depth + 1);
    }
    return absl::InvalidArgumentError(absl::StrCat("unknown constraint '", e.name, "' at column ",
                                                   e.column, "; registered: ", registry.NameList()));
  }
  Expr out = e;
  out.children.clear();
  for (const auto& c : e.children) {
    auto expanded = ExpandAliases(c, registry, depth);
    if (!expanded.ok()) return expanded.status();
    // Keep n-ary nodes flat when an alias of the same operator is spliced in.
    if (expanded->op == e.op && (e.op == Expr::Op::kAnd || e.op == Expr::Op::kOr) &&
        c.op == Expr::Op::kName) {
      for (auto& g : expanded->children) out.children.push_back(std::move(g));
    } else {
      out.children.push_back(std::move(*expanded));
    }
  }
  return out;
}

absl::StatusOr<std::shared_ptr<const Node>> Build(
    const Expr& e, const ConstraintRegistry& registry, const nlohmann::json& options,
    std::map<std::string, std::shared_ptr<const Constraint>>* instances) {
  auto node = std::make_shared<Node>();
  node->op = e.op;
  node->expr = &e;
  if (e.op == Expr::Op::kName) {
    const ConstraintInfo* info = registry.Find(e.name);
    if (info == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("unknown constraint '", e.name,
                                                     "'; registered: ", registry.NameList()));
    }
    node->name = e.name;
    node->kind = info->kind;
    node->cost = info->cost;
    auto it = instances->find(e.name);
    if (it == instances->end()) {
      nlohmann::json opts = nlohmann::json::object();
      if (options.is_object() && options.contains(e.name)) opts = options.at(e.name);
      auto made = info->factory(opts);
      if (!made.ok()) return made.status();
      it = instances->emplace(e.name, std::shared_ptr<const Constraint>(std::move(*made))).first;
    }
    node->constraint = it->second;
    return std::shared_ptr<const Node>(node);
  }
  for (const auto& c : e.children) {
    auto child = Build(c, registry, options, instances);
    if (!child.ok()) return child.status();
    node->children.push_back(std::move(*child));
  }
  return std::shared_ptr<const Node>(node);
}

bool AnyPart(const Node& n, bool node_part) {
  if (n.op == Expr::Op::kName) return node_part ? HasNodePart(n.kind) : HasEdgePart(n.kind);
  for (const auto& c : n.children) {
    if (AnyPart(*c, node_part)) return true;
  }
  return false;
}

double Cost(const Node& n, bool node_part) {
  if (n.op == Expr::Op::kName) {
    const bool has = node_part ? HasNodePart(n.kind) : HasEdgePart(n.kind);
    return has ? n.cost : 0.0;
  }
  double total = 0.0;
  for (const auto& c : n.children) total += Cost(*c, node_part);
  return total;
}

void Count(std::map<std::string, ConstraintCounter>& map, const std::string& name, double p,
           double p_min) {
  ConstraintCounter& c = map[name];
  ++c.evaluations;
  if (p > p_min) {
    ++c.passes;
  } else {
    ++c.rejections;
  }
}

template <typename Leaf>
double Evaluate(const Node& n, const Leaf& leaf) {
  switch (n.op) {
    case Expr::Op::kName:
      return leaf(n);
    case Expr::Op::kNot:
      return 1.0 - Evaluate(*n.children[0], leaf);  // Eq. 3
    case Expr::Op::kAnd: {
      double p = 1.0;
      for (const auto& c : n.children) p *= Evaluate(*c, leaf);  // Eq. 4
      return p;
    }
    case Expr::Op::kOr: {
      double q = 1.0;  // probability that no disjunct holds
      for (const auto& c : n.children) q *= 1.0 - Evaluate(*c, leaf);  // Eq. 5
      return 1.0 - q;
    }
  }
  return 0.0;
}

void CollectWarnings(const Node& n, bool negated, std::vector<std::string>* out) {
  if (n.op == Expr::Op::kName) {
    if (negated && n.kind != ConstraintKind::kBoth) {
      const bool edge_only = n.kind == ConstraintKind::kEdge;
      out->push_back(absl::StrCat(
          "'!", n.name, "' negates a constraint with no ", edge_only ? "node" : "edge",
          " part: that part is 1 - 1 = 0 and rejects every ", edge_only ? "candidate" : "pair"));
    }
    return;
  }
  const bool flip = n.op == Expr::Op::kNot;
  for (const auto& c : n.children) CollectWarnings(*c, negated != flip, out);
}

}  // namespace

void ConstraintCounters::Merge(const ConstraintCounters& other) {
  for (const auto& [name, c] : other.node) {
    auto& mine = node[name];
    mine.evaluations += c.evaluations;
    mine.passes += c.passes;
    mine.rejections += c.rejections;
  }
  for (const auto& [name, c] : other.edge) {
    auto& mine = edge[name];
    mine.evaluations += c.evaluations;
    mine.passes += c.passes;
    mine.rejections += c.rejections;
  }
}

std::map<std::string, uint64_t> ConstraintCounters::EvaluationsByName() const {
  std::map<std::string, uint64_t> out;
  for (const auto& [name, c] : node) out[name] += c.evaluations;
  for (const auto& [name, c] : edge) out[name] += c.evaluations;
  return out;
}

nlohmann::json ConstraintCounters::ToJson() const {
  auto part = [](const std::map<std::string, ConstraintCounter>& m) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [name, c] : m) {
      j[name] = {{"evaluations", c.evaluations}, {"passes", c.passes}, {"rejections", c.rejections}};
    }
    return j;
  };
  return {{"node", part(node)}, {"edge", part(edge)}};
}

absl::StatusOr<BoundExpression> BoundExpression::Bind(const Expr& expr,
                                                      const ConstraintRegistry& registry,
                                                      const nlohmann::json& options) {
  if (!options.is_null() && !options.is_object()) {
    return absl::InvalidArgumentError("constraint options must be a JSON object keyed by name");
  }
  auto expanded = ExpandAliases(expr, registry, 0);
  if (!expanded.ok()) return expanded.status();
  auto shared_expr = std::make_shared<const Expr>(std::move(*expanded));
  std::map<std::string, std::shared_ptr<const Constraint>> instances;
  auto root = Build(*shared_expr, registry, options, &instances);
  if (!root.ok()) return root.status();
  return BoundExpression(std::move(shared_expr), std::move(*root));
}

absl::StatusOr<BoundExpression> BoundExpression::Parse(std::string_view text,
                                                       const ConstraintRegistry& registry,
                                                       const nlohmann::json& options) {
  auto expr = ParseExpression(text);
  if (!expr.ok()) return expr.status();
  return Bind(*expr, registry, options);
}

namespace {
// A part with no constraint of its kind is a constant (1, or 0 under a negation): it "has" that
// part unless the constant is 1, so that `!seq` keeps its node part of 0.
bool HasPart(const Node& root, bool node_part) {
  if (AnyPart(root, node_part)) return true;
  return Evaluate(root, [](const Node&) { return 1.0; }) != 1.0;
}
}  // namespace

bool BoundExpression::has_node_part() const { return HasPart(*root_, true); }
bool BoundExpression::has_edge_part() const { return HasPart(*root_, false); }
double BoundExpression::node_cost() const { return Cost(*root_, true); }
double BoundExpression::edge_cost() const { return Cost(*root_, false); }

double BoundExpression::NodeProbability(const Candidate& h, double p_min,
                                        ConstraintCounters* counters) const {
  return Evaluate(*root_, [&](const Node& leaf) {
    if (!HasNodePart(leaf.kind)) return 1.0;
    const double p = leaf.constraint->NodeProbability(h);
    if (counters != nullptr) Count(counters->node, leaf.name, p, p_min);
    return p;
  });
}

double BoundExpression::EdgeProbability(const Candidate& hi, const Candidate& hj, double p_min,
                                        ConstraintCounters* counters) const {
  return Evaluate(*root_, [&](const Node& leaf) {
    if (!HasEdgePart(leaf.kind)) return 1.0;
    const double p = leaf.constraint->EdgeProbability(hi, hj);
    if (counters != nullptr) Count(counters->edge, leaf.name, p, p_min);
    return p;
  });
}

namespace {

std::optional<double> ReachOf(const Node& n) {
  switch (n.op) {
    case Expr::Op::kName:
      return HasEdgePart(n.kind) ? n.constraint->EdgeReach() : std::nullopt;
    case Expr::Op::kAnd: {
      std::optional<double> reach;
      for (const auto& c : n.children) {
        const std::optional<double> r = ReachOf(*c);
        if (r.has_value() && (!reach.has_value() || *r < *reach)) reach = r;
      }
      return reach;
    }
    case Expr::Op::kOr: {
      std::optional<double> reach;
      for (const auto& c : n.children) {
        const std::optional<double> r = ReachOf(*c);
        if (!r.has_value()) return std::nullopt;
        reach = reach.has_value() ? std::max(*reach, *r) : *r;
      }
      return reach;
    }
    default:
      return std::nullopt;  // a negation turns 0 into 1
  }
}

}  // namespace

std::optional<double> BoundExpression::EdgeReach() const { return ReachOf(*root_); }

std::vector<BoundExpression> BoundExpression::Conjuncts() const {
  std::vector<BoundExpression> out;
  if (root_->op == Expr::Op::kAnd) {
    for (const auto& c : root_->children) {
      // The sub-expression is kept alive by sharing ownership of the whole expression.
      std::shared_ptr<const Expr> sub(expr_, c->expr);
      out.push_back(BoundExpression(std::move(sub), c));
    }
  } else {
    out.push_back(*this);
  }
  return out;
}

std::vector<std::string> BoundExpression::Warnings() const {
  std::vector<std::string> out;
  CollectWarnings(*root_, false, &out);
  return out;
}

}  // namespace lrod::discovery
