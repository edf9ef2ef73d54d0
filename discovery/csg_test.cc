#include "discovery/csg.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "discovery/constraints/sequencing.h"
#include "discovery/disjoint_sets.h"
#include "discovery/testing/fake_constraints.h"

namespace lrod::discovery {
namespace {

using testing::Constant;
using testing::FakeSpec;
using testing::HashUnit;
using testing::RegisterFake;

std::vector<Candidate> MakeCandidates(size_t n, size_t per_sequence = 1000) {
  std::vector<Candidate> out(n);
  for (size_t i = 0; i < n; ++i) {
    out[i].id = i;
    out[i].sequence_id = i / per_sequence;
  }
  return out;
}

void ExpectSameGraph(const Csg& x, const Csg& y, const std::string& context) {
  ASSERT_EQ(x.nodes, y.nodes) << context;
  ASSERT_EQ(x.node_weights.size(), y.node_weights.size()) << context;
  for (size_t i = 0; i < x.node_weights.size(); ++i) {
    EXPECT_NEAR(x.node_weights[i], y.node_weights[i], 1e-12) << context;
  }
  ASSERT_EQ(x.edges.size(), y.edges.size()) << context;
  for (size_t i = 0; i < x.edges.size(); ++i) {
    EXPECT_EQ(x.edges[i].a, y.edges[i].a) << context;
    EXPECT_EQ(x.edges[i].b, y.edges[i].b) << context;
    EXPECT_NEAR(x.edges[i].weight, y.edges[i].weight, 1e-12) << context;
  }
}

TEST(Algorithm1, KeepsOnlyProbabilitiesAbovePMin) {
  ConstraintRegistry r;
  FakeSpec spec;
  spec.kind = ConstraintKind::kBoth;
  spec.node = [](uint64_t id) { return id == 0 ? 0.5 : 0.9; };  // exactly p_min: dropped
  spec.edge = [](uint64_t a, uint64_t b) { return a == 1 && b == 2 ? 0.51 : 0.5; };
  RegisterFake(r, "f", spec);
  auto theta = BoundExpression::Parse("f", r);
  ASSERT_TRUE(theta.ok());
  const auto candidates = MakeCandidates(4);
  ConstraintCounters counters;
  const Csg g = BuildCsg(candidates, *theta, CsgOptions{}, &counters);
  EXPECT_EQ(g.nodes, (std::vector<uint32_t>{1, 2, 3}));
  EXPECT_EQ(g.node_weights, (std::vector<double>{0.9, 0.9, 0.9}));
  ASSERT_EQ(g.edges.size(), 1u);
  EXPECT_EQ(g.edges[0], (CsgEdge{1, 2, 0.51}));
  // Node part on all 4 candidates, edge part on the 3 pairs of kept nodes.
  EXPECT_EQ(counters.node["f"], (ConstraintCounter{4, 3, 1}));
  EXPECT_EQ(counters.edge["f"], (ConstraintCounter{3, 1, 2}));
}

TEST(Algorithm1, WeightsAreProductsOfThePassedProbabilities) {
  ConstraintRegistry r;
  RegisterFake(r, "x", Constant(ConstraintKind::kBoth, 0.9, 0.8));
  RegisterFake(r, "y", Constant(ConstraintKind::kBoth, 0.8, 0.9));
  auto theta = BoundExpression::Parse("x & y", r);
  ASSERT_TRUE(theta.ok());
  const auto candidates = MakeCandidates(3);
  const Csg g = BuildCsg(candidates, *theta, CsgOptions{}, nullptr);
  ASSERT_EQ(g.num_nodes(), 3u);
  EXPECT_DOUBLE_EQ(g.node_weights[0], 0.9 * 0.8);
  ASSERT_EQ(g.num_edges(), 3u);
  EXPECT_DOUBLE_EQ(g.edges[2].weight, 0.8 * 0.9);
}

TEST(Algorithm2, StopsAtTheFirstFailingConjunct) {
  ConstraintRegistry r;
  RegisterFake(r, "reject_odd", [] {
    FakeSpec s;
    s.kind = ConstraintKind::kNode;
    s.node = [](uint64_t id) { return id % 2 == 0 ? 1.0 : 0.0; };
    return s;
  }(), 1.0);
  RegisterFake(r, "reject_all_pairs", Constant(ConstraintKind::kEdge, 1, 0), 2.0);
  RegisterFake(r, "expensive", Constant(ConstraintKind::kBoth, 1, 1), 100.0);
  auto rest = BoundExpression::Parse("expensive & reject_all_pairs & reject_odd", r);
  ASSERT_TRUE(rest.ok());
  const auto candidates = MakeCandidates(6);
  ConstraintCounters counters;
  const Csg g = BuildCsgCascade(candidates, Csg::Complete(6), *rest, CsgOptions{}, &counters);
  EXPECT_EQ(g.nodes, (std::vector<uint32_t>{0, 2, 4}));
  EXPECT_TRUE(g.edges.empty());
  // Cheapest first: reject_odd sees all 6 nodes; `expensive` only the 3 survivors.
  EXPECT_EQ(counters.node["reject_odd"], (ConstraintCounter{6, 3, 3}));
  EXPECT_EQ(counters.node["expensive"], (ConstraintCounter{3, 3, 0}));
  // Edges among the 3 survivors: reject_all_pairs fails each, `expensive` is never asked.
  EXPECT_EQ(counters.edge["reject_all_pairs"], (ConstraintCounter{3, 0, 3}));
  EXPECT_EQ(counters.edge.count("expensive"), 0u);
}

TEST(Algorithm2, AsWrittenOrderEvaluatesInTheGivenOrder) {
  ConstraintRegistry r;
  RegisterFake(r, "dear_reject", Constant(ConstraintKind::kEdge, 1, 0), 100.0);
  RegisterFake(r, "cheap_pass", Constant(ConstraintKind::kEdge, 1, 1), 1.0);
  auto rest = BoundExpression::Parse("dear_reject & cheap_pass", r);
  ASSERT_TRUE(rest.ok());
  const auto candidates = MakeCandidates(4);
  CsgOptions as_written;
  as_written.cascade_order = CsgOptions::CascadeOrder::kAsWritten;
  ConstraintCounters written, cheapest;
  BuildCsgCascade(candidates, Csg::Complete(4), *rest, as_written, &written);
  BuildCsgCascade(candidates, Csg::Complete(4), *rest, CsgOptions{}, &cheapest);
  EXPECT_EQ(written.edge["dear_reject"].evaluations, 6u);
  EXPECT_EQ(written.edge.count("cheap_pass"), 0u);
  EXPECT_EQ(cheapest.edge["cheap_pass"].evaluations, 6u);
  EXPECT_EQ(cheapest.edge["dear_reject"].evaluations, 6u);
}

TEST(Algorithm2, EachFactorRuleDiffersFromRunningProductOnSoftConstraints) {
  ConstraintRegistry r;
  RegisterFake(r, "s1", Constant(ConstraintKind::kEdge, 1, 0.7));
  RegisterFake(r, "s2", Constant(ConstraintKind::kEdge, 1, 0.7));
  auto rest = BoundExpression::Parse("s1 & s2", r);
  ASSERT_TRUE(rest.ok());
  const auto candidates = MakeCandidates(2);
  const Csg product = BuildCsgCascade(candidates, Csg::Complete(2), *rest, CsgOptions{}, nullptr);
  EXPECT_TRUE(product.edges.empty());  // 0.49 <= 0.5, as Algorithm 1 decides
  CsgOptions each;
  each.cascade_rule = CsgOptions::CascadeRule::kEachFactor;
  const Csg factor = BuildCsgCascade(candidates, Csg::Complete(2), *rest, each, nullptr);
  ASSERT_EQ(factor.edges.size(), 1u);  // each 0.7 > 0.5 passes on its own
  EXPECT_DOUBLE_EQ(factor.edges[0].weight, 0.7 * 0.7);
}

// Random constraint f<k> with a random kind, hard or soft, probabilities hashed from ids.
void RegisterRandomConstraints(ConstraintRegistry& r, std::mt19937& rng, int count) {
  for (int k = 0; k < count; ++k) {
    FakeSpec s;
    const int kind = static_cast<int>(rng() % 3);
    s.kind = kind == 0 ? ConstraintKind::kNode : kind == 1 ? ConstraintKind::kEdge : ConstraintKind::kBoth;
    const bool hard = rng() % 2 == 0;
    const uint64_t salt = rng();
    // Soft values mostly high, so that conjunctions of several keep some survivors.
    s.node = [hard, salt](uint64_t id) {
      const double u = HashUnit(salt, id);
      return hard ? (u < 0.8 ? 1.0 : 0.0) : 0.6 + 0.4 * u;
    };
    s.edge = [hard, salt](uint64_t a, uint64_t b) {
      const double u = HashUnit(salt, a, b);
      return hard ? (u < 0.7 ? 1.0 : 0.0) : 0.55 + 0.45 * u;
    };
    RegisterFake(r, "f" + std::to_string(k), s, 1.0 + static_cast<double>(rng() % 100));
  }
}

TEST(Algorithm2Property, SameGraphAsAlgorithm1AndNoMoreEvaluations) {
  std::mt19937 rng(20130506);
  for (int trial = 0; trial < 60; ++trial) {
    ConstraintRegistry r;
    RegisterRandomConstraints(r, rng, 6);
    // A conjunction of 1-5 distinct primitives, in random order.
    std::vector<int> ids = {0, 1, 2, 3, 4, 5};
    std::shuffle(ids.begin(), ids.end(), rng);
    const int terms = 1 + static_cast<int>(rng() % 5);
    std::string text;
    for (int t = 0; t < terms; ++t) text += (t ? " & f" : "f") + std::to_string(ids[t]);
    auto theta = BoundExpression::Parse(text, r);
    ASSERT_TRUE(theta.ok()) << theta.status();
    const auto candidates = MakeCandidates(5 + rng() % 30);

    ConstraintCounters c1, c2;
    const Csg g1 = BuildCsg(candidates, *theta, CsgOptions{}, &c1);
    const Csg g2 = BuildCsgCascade(candidates, Csg::Complete(candidates.size()), *theta,
                                   CsgOptions{}, &c2);
    ExpectSameGraph(g1, g2, text);
    const Csg g3 = BuildCsgCascadeFromComplete(candidates, theta->Conjuncts(), CsgOptions{}, nullptr);
    ExpectSameGraph(g1, g3, text + " (implicit complete graph)");
    for (const auto& [name, count] : c2.EvaluationsByName()) {
      EXPECT_LE(count, c1.EvaluationsByName()[name]) << text << ": " << name;
    }
  }
}

TEST(Algorithm2, ThreadsGiveTheSameGraphAndCounters) {
  std::mt19937 rng(7);
  ConstraintRegistry r;
  RegisterRandomConstraints(r, rng, 3);
  auto theta = BoundExpression::Parse("f0 & f1 & f2", r);
  ASSERT_TRUE(theta.ok()) << theta.status();
  const auto candidates = MakeCandidates(120);  // 7,140 pairs: 14 chunks
  const Csg theta0 = Csg::Complete(candidates.size());
  ConstraintCounters one_counters;
  const Csg one = BuildCsgCascade(candidates, theta0, *theta, CsgOptions{}, &one_counters);
  ASSERT_GT(one.num_edges(), 0u);
  ASSERT_LT(one.num_edges(), theta0.num_edges());
  for (int threads : {2, 3, 8}) {
    CsgOptions options;
    options.threads = threads;
    ConstraintCounters counters;
    const Csg many = BuildCsgCascade(candidates, theta0, *theta, options, &counters);
    ExpectSameGraph(one, many, "threads " + std::to_string(threads));
    EXPECT_EQ(counters.ToJson(), one_counters.ToJson()) << threads;
  }
  CsgOptions bad;
  bad.threads = 0;
  EXPECT_EQ(bad.Validate().message(), "csg.threads must be >= 1, got 0");
}

// The components of a graph, as each node's smallest fellow member.
std::vector<uint32_t> ComponentRoots(const Csg& g) {
  DisjointSets sets(g.num_candidates);
  for (const CsgEdge& e : g.edges) sets.Union(e.a, e.b);
  std::vector<uint32_t> roots;
  for (uint32_t i : g.nodes) roots.push_back(sets.Find(i));
  return roots;
}

TEST(Algorithm2, SkippingConnectedPairsKeepsTheComponentsWithFewerEvaluations) {
  std::mt19937 rng(11);
  ConstraintRegistry r;
  RegisterRandomConstraints(r, rng, 3);
  auto theta = BoundExpression::Parse("f0 & f1 & f2", r);
  ASSERT_TRUE(theta.ok()) << theta.status();
  const auto candidates = MakeCandidates(120);
  const Csg theta0 = Csg::Complete(candidates.size());
  ConstraintCounters full_counters;
  const Csg full = BuildCsgCascade(candidates, theta0, *theta, CsgOptions{}, &full_counters);
  CsgOptions skip;
  skip.skip_connected = true;
  ConstraintCounters skip_counters;
  const Csg skipped = BuildCsgCascade(candidates, theta0, *theta, skip, &skip_counters);
  EXPECT_EQ(skipped.nodes, full.nodes);
  EXPECT_EQ(ComponentRoots(skipped), ComponentRoots(full));
  EXPECT_LT(skipped.num_edges(), full.num_edges());
  // Every kept edge is one of the full graph's, with its weight.
  for (const CsgEdge& e : skipped.edges) {
    EXPECT_TRUE(std::find(full.edges.begin(), full.edges.end(), e) != full.edges.end()) << e.a << "-" << e.b;
  }
  EXPECT_LT(skip_counters.edge.begin()->second.evaluations, full_counters.edge.begin()->second.evaluations);
  // The same graph and counters for any number of threads.
  for (int threads : {2, 3}) {
    skip.threads = threads;
    ConstraintCounters counters;
    const Csg many = BuildCsgCascade(candidates, theta0, *theta, skip, &counters);
    ExpectSameGraph(skipped, many, "threads " + std::to_string(threads));
    EXPECT_EQ(counters.ToJson(), skip_counters.ToJson()) << threads;
  }
}

TEST(Algorithm2Property, CompoundConjunctsGiveAlgorithm1Graph) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 40; ++trial) {
    ConstraintRegistry r;
    RegisterRandomConstraints(r, rng, 6);
    const std::string text = "f0 & (f1 | !f2) & f3 & !(f4 & f5)";
    auto theta = BoundExpression::Parse(text, r);
    ASSERT_TRUE(theta.ok());
    const auto candidates = MakeCandidates(20);
    const Csg g1 = BuildCsg(candidates, *theta, CsgOptions{}, nullptr);
    const Csg g2 = BuildCsgCascade(candidates, Csg::Complete(candidates.size()), *theta,
                                   CsgOptions{}, nullptr);
    ExpectSameGraph(g1, g2, text);
  }
}

TEST(Algorithm2Property, EachFactorEqualsAlgorithm1ForHardConstraints) {
  ConstraintRegistry r;
  for (int k = 0; k < 3; ++k) {
    FakeSpec s;
    s.kind = ConstraintKind::kBoth;
    s.node = [k](uint64_t id) { return HashUnit(k, id) < 0.8 ? 1.0 : 0.0; };
    s.edge = [k](uint64_t a, uint64_t b) { return HashUnit(k, a, b) < 0.6 ? 1.0 : 0.0; };
    RegisterFake(r, "h" + std::to_string(k), s, 3.0 - k);
  }
  auto theta = BoundExpression::Parse("h0 & h1 & h2", r);
  ASSERT_TRUE(theta.ok());
  const auto candidates = MakeCandidates(40);
  CsgOptions each;
  each.cascade_rule = CsgOptions::CascadeRule::kEachFactor;
  ExpectSameGraph(BuildCsg(candidates, *theta, CsgOptions{}, nullptr),
                  BuildCsgCascade(candidates, Csg::Complete(40), *theta, each, nullptr), "hard");
}

TEST(EdgeCascadeProperty, DecidesAndCountsEachPairAsTheCascadeOverTheGraph) {
  std::mt19937 rng(20261221);
  size_t compared = 0, rejected = 0;
  for (int trial = 0; trial < 40; ++trial) {
    ConstraintRegistry r;
    RegisterRandomConstraints(r, rng, 5);
    std::string text = "f0";
    for (int k = 1; k < 5; ++k) text += (rng() % 3 == 0 ? " | f" : " & f") + std::to_string(k);
    auto rest = BoundExpression::Parse(text, r);
    ASSERT_TRUE(rest.ok()) << rest.status();
    CsgOptions options;
    if (trial % 2 == 1) options.cascade_rule = CsgOptions::CascadeRule::kEachFactor;
    options.p_min = trial % 3 == 0 ? 0.9 : 0.5;
    const auto candidates = MakeCandidates(12);
    const Csg theta0 = Csg::Complete(candidates.size());
    ConstraintCounters graph_counters;
    const Csg g = BuildCsgCascade(candidates, theta0, *rest, options, &graph_counters);
    // The cascade looks at the edges whose ends survived the node conjuncts.
    std::vector<uint8_t> kept(candidates.size(), 0);
    for (uint32_t i : g.nodes) kept[i] = 1;
    const EdgeCascade cascade(rest->Conjuncts(), options);
    ConstraintCounters pair_counters;
    std::vector<std::pair<uint32_t, uint32_t>> survived;
    for (const CsgEdge& e : theta0.edges) {
      if (!kept[e.a] || !kept[e.b]) continue;
      ++compared;
      if (cascade.Survives(candidates[e.a], candidates[e.b], &pair_counters)) {
        survived.push_back({e.a, e.b});
      } else {
        ++rejected;
      }
    }
    std::vector<std::pair<uint32_t, uint32_t>> expected;
    for (const CsgEdge& e : g.edges) expected.push_back({e.a, e.b});
    EXPECT_EQ(survived, expected) << text << " trial " << trial;
    EXPECT_EQ(pair_counters.edge, graph_counters.edge) << text << " trial " << trial;
  }
  EXPECT_GT(rejected, 0u);
  EXPECT_GT(compared, rejected);
}

TEST(SequenceGraph, JoinsKeptCandidatesOfTheSameSequenceOnly) {
  auto candidates = MakeCandidates(7, /*per_sequence=*/3);  // sequences {0,1,2} {3,4,5} {6}
  candidates[1].frame_kept = false;
  ConstraintCounters counters;
  const Csg g = SequenceGraph(candidates, &counters);
  EXPECT_EQ(g.nodes, (std::vector<uint32_t>{0, 2, 3, 4, 5, 6}));
  const std::vector<CsgEdge> expected = {{0, 2, 1.0}, {3, 4, 1.0}, {3, 5, 1.0}, {4, 5, 1.0}};
  EXPECT_EQ(g.edges, expected);
  EXPECT_EQ(counters.node["motion"], (ConstraintCounter{7, 6, 1}));
  EXPECT_EQ(counters.edge["seq"], (ConstraintCounter{4, 4, 0}));
}

TEST(PlannedCsg, SequencedConjunctionEqualsAlgorithm1WithFewerEvaluations) {
  ConstraintRegistry r;
  r.Add<MotionConstraint>();
  r.Add<SeqConstraint>();
  FakeSpec similar;
  similar.kind = ConstraintKind::kEdge;
  similar.edge = [](uint64_t a, uint64_t b) { return HashUnit(a, b) < 0.5 ? 0.9 : 0.1; };
  RegisterFake(r, "similar", similar, 50.0);
  auto theta = BoundExpression::Parse("motion & seq & similar", r);
  ASSERT_TRUE(theta.ok());
  auto candidates = MakeCandidates(60, /*per_sequence=*/10);
  for (size_t i = 0; i < candidates.size(); i += 7) candidates[i].frame_kept = false;

  ConstraintCounters full, planned;
  const Csg g1 = BuildCsg(candidates, *theta, CsgOptions{}, &full);
  const Csg g2 = BuildCsgPlanned(candidates, *theta, CsgOptions{}, &planned);
  ExpectSameGraph(g1, g2, "motion & seq & similar");
  // Algorithm 1 compares every pair of the 51 kept candidates; the plan only pairs inside the
  // 6 sequences of 10 (minus the dropped frames).
  EXPECT_EQ(full.edge["similar"].evaluations, 51u * 50u / 2u);
  uint64_t in_sequence_pairs = 0;
  for (uint64_t s = 0; s < 6; ++s) {
    uint64_t kept = 0;
    for (const auto& c : candidates) kept += c.sequence_id == s && c.frame_kept;
    in_sequence_pairs += kept * (kept - 1) / 2;
  }
  EXPECT_EQ(planned.edge["similar"].evaluations, in_sequence_pairs);
  EXPECT_EQ(planned.edge["seq"].evaluations, in_sequence_pairs);
}

TEST(PlannedCsg, ConjunctionWithoutSeqCascadesOverAllPairs) {
  ConstraintRegistry r;
  r.Add<MotionConstraint>();
  RegisterFake(r, "similar", Constant(ConstraintKind::kEdge, 1, 0.9), 50.0);
  auto theta = BoundExpression::Parse("similar & motion", r);
  ASSERT_TRUE(theta.ok());
  auto candidates = MakeCandidates(10, 2);
  candidates[0].frame_kept = false;
  ConstraintCounters counters;
  const Csg g = BuildCsgPlanned(candidates, *theta, CsgOptions{}, &counters);
  EXPECT_EQ(g.num_nodes(), 9u);
  EXPECT_EQ(g.num_edges(), 36u);
  EXPECT_EQ(counters.edge["similar"].evaluations, 36u);
}

TEST(PlannedCsg, NonConjunctionUsesAlgorithm1) {
  ConstraintRegistry r;
  RegisterFake(r, "x", Constant(ConstraintKind::kBoth, 0.3, 0.2));
  RegisterFake(r, "y", Constant(ConstraintKind::kBoth, 0.4, 0.9));
  auto theta = BoundExpression::Parse("x | y", r);
  ASSERT_TRUE(theta.ok());
  const auto candidates = MakeCandidates(5);
  ExpectSameGraph(BuildCsg(candidates, *theta, CsgOptions{}, nullptr),
                  BuildCsgPlanned(candidates, *theta, CsgOptions{}, nullptr), "x | y");
}

TEST(CsgOptions, ValidateNamesTheField) {
  CsgOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.p_min = 1.0;
  EXPECT_EQ(o.Validate().message(), "csg.p_min must lie in [0, 1), got 1");
}

TEST(CsgOptions, JsonRoundTrip) {
  CsgOptions o;
  o.p_min = 0.25;
  o.cascade_rule = CsgOptions::CascadeRule::kEachFactor;
  o.cascade_order = CsgOptions::CascadeOrder::kAsWritten;
  const nlohmann::json j = o;
  const CsgOptions back = j.get<CsgOptions>();
  EXPECT_EQ(back.p_min, 0.25);
  EXPECT_EQ(back.cascade_rule, CsgOptions::CascadeRule::kEachFactor);
  EXPECT_EQ(back.cascade_order, CsgOptions::CascadeOrder::kAsWritten);
  EXPECT_THROW(nlohmann::json({{"cascade_rule", "fastest"}}).get<CsgOptions>(),
               nlohmann::json::exception);
}

}  // namespace
}  // namespace lrod::discovery
