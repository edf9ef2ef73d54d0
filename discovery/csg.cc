#include "discovery/csg.h"

#include <algorithm>
#include <map>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "common/thread_pool.h"
#include "discovery/disjoint_sets.h"

namespace lrod::discovery {
namespace {

void CountDecision(std::map<std::string, ConstraintCounter>& map, const std::string& name,
                   bool passed) {
  ConstraintCounter& c = map[name];
  ++c.evaluations;
  if (passed) {
    ++c.passes;
  } else {
    ++c.rejections;
  }
}

struct Term {
  BoundExpression expr;
  std::string label;
  double cost;
};

std::vector<Term> OrderedTerms(std::span<const BoundExpression> conjuncts,
                               const CsgOptions& options, bool node_part) {
  std::vector<Term> terms;
  for (const BoundExpression& c : conjuncts) {
    if (node_part ? !c.has_node_part() : !c.has_edge_part()) continue;
    const double cost = node_part ? c.node_cost() : c.edge_cost();
    std::string label = c.ToString();
    terms.push_back({c, std::move(label), cost});
  }
  if (options.cascade_order == CsgOptions::CascadeOrder::kCheapestFirst) {
    std::stable_sort(terms.begin(), terms.end(),
                     [](const Term& x, const Term& y) { return x.cost < y.cost; });
  }
  return terms;
}

// One step of the cascade: folds p into the weight and says whether the item survives.
bool Survives(double p, double* weight, const CsgOptions& options) {
  *weight *= p;
  if (options.cascade_rule == CsgOptions::CascadeRule::kRunningProduct) {
    return *weight > options.p_min;
  }
  return p > options.p_min;
}

}  // namespace

absl::Status CsgOptions::Validate() const {
  if (!(p_min >= 0.0 && p_min < 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat("csg.p_min must lie in [0, 1), got ", p_min));
  }
  if (threads < 1) return absl::InvalidArgumentError(absl::StrCat("csg.threads must be >= 1, got ", threads));
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const CsgOptions& o) {
  j = {{"p_min", o.p_min},
       {"cascade_rule",
        o.cascade_rule == CsgOptions::CascadeRule::kRunningProduct ? "running_product"
                                                                    : "each_factor"},
       {"cascade_order",
        o.cascade_order == CsgOptions::CascadeOrder::kCheapestFirst ? "cheapest_first"
                                                                     : "as_written"}};
}

void from_json(const nlohmann::json& j, CsgOptions& o) {
  o.p_min = j.value("p_min", o.p_min);
  if (j.contains("cascade_rule")) {
    const std::string rule = j.at("cascade_rule").get<std::string>();
    if (rule == "running_product") {
      o.cascade_rule = CsgOptions::CascadeRule::kRunningProduct;
    } else if (rule == "each_factor") {
      o.cascade_rule = CsgOptions::CascadeRule::kEachFactor;
    } else {
      throw nlohmann::json::other_error::create(
          501, "csg.cascade_rule must be running_product or each_factor, got " + rule, &j);
    }
  }
  if (j.contains("cascade_order")) {
    const std::string order = j.at("cascade_order").get<std::string>();
    if (order == "cheapest_first") {
      o.cascade_order = CsgOptions::CascadeOrder::kCheapestFirst;
    } else if (order == "as_written") {
      o.cascade_order = CsgOptions::CascadeOrder::kAsWritten;
    } else {
      throw nlohmann::json::other_error::create(
          501, "csg.cascade_order must be cheapest_first or as_written, got " + order, &j);
    }
  }
}

Csg Csg::Complete(size_t num_candidates) {
  Csg g;
  g.num_candidates = num_candidates;
  g.nodes.resize(num_candidates);
  std::iota(g.nodes.begin(), g.nodes.end(), 0u);
  g.node_weights.assign(num_candidates, 1.0);
  g.edges.reserve(num_candidates * (num_candidates - (num_candidates > 0)) / 2);
  for (uint32_t a = 0; a < num_candidates; ++a) {
    for (uint32_t b = a + 1; b < num_candidates; ++b) g.edges.push_back({a, b, 1.0});
  }
  return g;
}

Csg BuildCsg(std::span<const Candidate> candidates, const BoundExpression& theta,
             const CsgOptions& options, ConstraintCounters* counters) {
  Csg g;
  g.num_candidates = candidates.size();
  for (uint32_t i = 0; i < candidates.size(); ++i) {
    const double p = theta.NodeProbability(candidates[i], options.p_min, counters);
    if (p > options.p_min) {
      g.nodes.push_back(i);
      g.node_weights.push_back(p);
    }
  }
  for (size_t x = 0; x < g.nodes.size(); ++x) {
    for (size_t y = x + 1; y < g.nodes.size(); ++y) {
      const uint32_t a = g.nodes[x], b = g.nodes[y];
      const double p = theta.EdgeProbability(candidates[a], candidates[b], options.p_min, counters);
      if (p > options.p_min) g.edges.push_back({a, b, p});
    }
  }
  return g;
}

namespace {

struct Cascade {
  std::vector<Term> node_terms;
  std::vector<Term> edge_terms;
};

Cascade MakeCascade(std::span<const BoundExpression> conjuncts, const CsgOptions& options) {
  return {OrderedTerms(conjuncts, options, /*node_part=*/true),
          OrderedTerms(conjuncts, options, /*node_part=*/false)};
}

// Lines 3-9 of Algorithm 2 for one node: folds the node conjuncts into *w, stops at a failure.
bool NodeSurvives(const Cascade& cascade, const Candidate& h, double* w, const CsgOptions& options,
                  ConstraintCounters* counters) {
  for (const Term& t : cascade.node_terms) {
    const double p = t.expr.NodeProbability(h, options.p_min, nullptr);
    const bool kept = Survives(p, w, options);
    if (counters != nullptr) CountDecision(counters->node, t.label, kept);
    if (!kept) return false;
  }
  return true;
}

// Lines 10-17 of Algorithm 2 for one edge.
bool EdgeSurvives(const Cascade& cascade, const Candidate& hi, const Candidate& hj, double* w,
                  const CsgOptions& options, ConstraintCounters* counters) {
  for (const Term& t : cascade.edge_terms) {
    const double p = t.expr.EdgeProbability(hi, hj, options.p_min, nullptr);
    const bool kept = Survives(p, w, options);
    if (counters != nullptr) CountDecision(counters->edge, t.label, kept);
    if (!kept) return false;
  }
  return true;
}

void CascadeNodes(std::span<const Candidate> candidates, const Cascade& cascade,
                  std::span<const uint32_t> nodes, std::span<const double> weights,
                  const CsgOptions& options, ConstraintCounters* counters, Csg* g) {
  for (size_t k = 0; k < nodes.size(); ++k) {
    double w = weights[k];
    if (NodeSurvives(cascade, candidates[nodes[k]], &w, options, counters)) {
      g->nodes.push_back(nodes[k]);
      g->node_weights.push_back(w);
    }
  }
}

}  // namespace

Csg BuildCsgCascade(std::span<const Candidate> candidates, const Csg& theta0,
                    std::span<const BoundExpression> conjuncts, const CsgOptions& options,
                    ConstraintCounters* counters) {
  const Cascade cascade = MakeCascade(conjuncts, options);
  Csg g;
  g.num_candidates = theta0.num_candidates;
  CascadeNodes(candidates, cascade, theta0.nodes, theta0.node_weights, options, counters, &g);
  std::vector<char> alive(theta0.num_candidates, 0);
  for (uint32_t i : g.nodes) alive[i] = 1;
  auto evaluate = [&](size_t begin, size_t end, std::vector<CsgEdge>* kept, ConstraintCounters* c) {
    for (size_t k = begin; k < end; ++k) {
      const CsgEdge& e = theta0.edges[k];
      if (!alive[e.a] || !alive[e.b]) continue;
      double w = e.weight;
      if (EdgeSurvives(cascade, candidates[e.a], candidates[e.b], &w, options, c)) kept->push_back({e.a, e.b, w});
    }
  };
  const size_t n = theta0.edges.size();
  if (options.skip_connected) {
    // Union-find over the kept edges; a chunk's edges are filtered against the earlier chunks'
    // unions, evaluated (in parallel pieces), then joined in order.
    DisjointSets connected(theta0.num_candidates);
    constexpr size_t kEdgesPerRound = 256, kEdgesPerPiece = 32;
    std::vector<size_t> pending;
    for (size_t begin = 0; begin < n; begin += kEdgesPerRound) {
      pending.clear();
      for (size_t k = begin; k < std::min(n, begin + kEdgesPerRound); ++k) {
        const CsgEdge& e = theta0.edges[k];
        if (alive[e.a] && alive[e.b] && connected.Find(e.a) != connected.Find(e.b)) pending.push_back(k);
      }
      std::vector<double> weight(pending.size(), -1.0);  // < 0: rejected
      const size_t pieces = (pending.size() + kEdgesPerPiece - 1) / kEdgesPerPiece;
      std::vector<ConstraintCounters> piece_counters(counters != nullptr ? pieces : 0);
      auto run_piece = [&](size_t piece) {
        ConstraintCounters* c = counters != nullptr ? &piece_counters[piece] : nullptr;
        for (size_t i = piece * kEdgesPerPiece; i < std::min(pending.size(), (piece + 1) * kEdgesPerPiece); ++i) {
          const CsgEdge& e = theta0.edges[pending[i]];
          double w = e.weight;
          if (EdgeSurvives(cascade, candidates[e.a], candidates[e.b], &w, options, c)) weight[i] = w;
        }
      };
      if (options.threads <= 1 || pieces <= 1) {
        for (size_t piece = 0; piece < pieces; ++piece) run_piece(piece);
      } else {
        ParallelFor(pieces, static_cast<unsigned>(options.threads), run_piece);
      }
      for (size_t i = 0; i < pending.size(); ++i) {
        if (weight[i] < 0.0) continue;
        const CsgEdge& e = theta0.edges[pending[i]];
        g.edges.push_back({e.a, e.b, weight[i]});
        connected.Union(e.a, e.b);
      }
      if (counters != nullptr) {
        for (const ConstraintCounters& c : piece_counters) counters->Merge(c);
      }
    }
    return g;
  }
  // Small graphs are not worth a thread.
  constexpr size_t kEdgesPerChunk = 512;
  if (options.threads <= 1 || n <= kEdgesPerChunk) {
    evaluate(0, n, &g.edges, counters);
    return g;
  }
  // Chunks, not one slice per thread: the costly pairs cluster (crowded places).
  const size_t chunks = (n + kEdgesPerChunk - 1) / kEdgesPerChunk;
  std::vector<std::vector<CsgEdge>> kept(chunks);
  std::vector<ConstraintCounters> chunk_counters(counters != nullptr ? chunks : 0);
  ParallelFor(chunks, static_cast<unsigned>(options.threads), [&](size_t k) {
    evaluate(k * kEdgesPerChunk, std::min(n, (k + 1) * kEdgesPerChunk), &kept[k],
             counters != nullptr ? &chunk_counters[k] : nullptr);
  });
  for (size_t k = 0; k < chunks; ++k) {
    g.edges.insert(g.edges.end(), kept[k].begin(), kept[k].end());
    if (counters != nullptr) counters->Merge(chunk_counters[k]);
  }
  return g;
}

Csg BuildCsgCascade(std::span<const Candidate> candidates, const Csg& theta0,
                    const BoundExpression& rest, const CsgOptions& options,
                    ConstraintCounters* counters) {
  const std::vector<BoundExpression> conjuncts = rest.Conjuncts();
  return BuildCsgCascade(candidates, theta0, conjuncts, options, counters);
}

Csg BuildCsgCascadeFromComplete(std::span<const Candidate> candidates,
                                std::span<const BoundExpression> conjuncts,
                                const CsgOptions& options, ConstraintCounters* counters) {
  const Cascade cascade = MakeCascade(conjuncts, options);
  Csg g;
  g.num_candidates = candidates.size();
  std::vector<uint32_t> all(candidates.size());
  std::iota(all.begin(), all.end(), 0u);
  const std::vector<double> ones(candidates.size(), 1.0);
  CascadeNodes(candidates, cascade, all, ones, options, counters, &g);
  for (size_t x = 0; x < g.nodes.size(); ++x) {
    for (size_t y = x + 1; y < g.nodes.size(); ++y) {
      const uint32_t a = g.nodes[x], b = g.nodes[y];
      double w = 1.0;
      if (EdgeSurvives(cascade, candidates[a], candidates[b], &w, options, counters)) {
        g.edges.push_back({a, b, w});
      }
    }
  }
  return g;
}

EdgeCascade::EdgeCascade(std::span<const BoundExpression> conjuncts, const CsgOptions& options)
    : options_(options) {
  for (auto& t : OrderedTerms(conjuncts, options, /*node_part=*/false)) {
    terms_.push_back({std::move(t.expr), std::move(t.label)});
  }
}

bool EdgeCascade::Survives(const Candidate& a, const Candidate& b, ConstraintCounters* counters) const {
  double weight = 1.0;
  for (const Term& t : terms_) {
    const double p = t.expr.EdgeProbability(a, b, options_.p_min, nullptr);
    const bool kept = discovery::Survives(p, &weight, options_);
    if (counters != nullptr) CountDecision(counters->edge, t.label, kept);
    if (!kept) return false;
  }
  return true;
}

Csg SequenceGraph(std::span<const Candidate> candidates, ConstraintCounters* counters) {
  Csg g;
  g.num_candidates = candidates.size();
  std::map<uint64_t, std::vector<uint32_t>> by_sequence;
  for (uint32_t i = 0; i < candidates.size(); ++i) {
    const bool kept = candidates[i].frame_kept;
    if (counters != nullptr) CountDecision(counters->node, "motion", kept);
    if (!kept) continue;
    g.nodes.push_back(i);
    g.node_weights.push_back(1.0);
    by_sequence[candidates[i].sequence_id].push_back(i);
  }
  for (const auto& [seq, members] : by_sequence) {
    for (size_t x = 0; x < members.size(); ++x) {
      for (size_t y = x + 1; y < members.size(); ++y) {
        g.edges.push_back({members[x], members[y], 1.0});
        if (counters != nullptr) CountDecision(counters->edge, "seq", true);
      }
    }
  }
  std::sort(g.edges.begin(), g.edges.end(), [](const CsgEdge& x, const CsgEdge& y) {
    return x.a != y.a ? x.a < y.a : x.b < y.b;
  });
  return g;
}

Csg BuildCsgPlanned(std::span<const Candidate> candidates, const BoundExpression& theta,
                    const CsgOptions& options, ConstraintCounters* counters) {
  if (theta.expr().op != Expr::Op::kAnd) return BuildCsg(candidates, theta, options, counters);
  const std::vector<BoundExpression> conjuncts = theta.Conjuncts();
  auto is_name = [](const BoundExpression& c, std::string_view name) {
    return c.expr().op == Expr::Op::kName && c.expr().name == name;
  };
  const bool has_motion =
      std::any_of(conjuncts.begin(), conjuncts.end(), [&](auto& c) { return is_name(c, "motion"); });
  const bool has_seq =
      std::any_of(conjuncts.begin(), conjuncts.end(), [&](auto& c) { return is_name(c, "seq"); });
  if (!(has_motion && has_seq)) {
    return BuildCsgCascadeFromComplete(candidates, conjuncts, options, counters);
  }
  std::vector<BoundExpression> rest;
  for (const BoundExpression& c : conjuncts) {
    if (!is_name(c, "motion") && !is_name(c, "seq")) rest.push_back(c);
  }
  const Csg theta0 = SequenceGraph(candidates, counters);
  return BuildCsgCascade(candidates, theta0, rest, options, counters);
}

}  // namespace lrod::discovery
