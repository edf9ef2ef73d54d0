// Global-step diagnostics against ground truth: runs the in-memory pipeline on a labelled
// dataset, labels every partial model with the ground-truth object most of its pure candidates
// lie on, and prints (1) one row per partial model and (2) for every pair of partial models of
// one object that ended in different objects, each conjunct of Θglobal's edge probability and
// the gap between their boxes — which constraint kept the revisits apart, and (3) every kept
// partial model that Θglobal's edge part would join to one dropped by its node part and left
// out of every object (GlobalStepOptions::join_dropped_p_min: its edges were weaker, or tied it
// to two objects), and (4) every pair of partial models
// on different ground-truth objects that Θglobal joined directly, with each conjunct's value
// (the edges that merged two objects), and (5) the same for pairs of one object (RIGHT_EDGE).
// Rows start with PM, PAIR, NEAR_DROPPED, WRONG_EDGE and RIGHT_EDGE;
// a summary of the first failing conjunct per pair comes between (2) and (3).
//
//   build/dev/bench/global_diag 'sim:kitchen?minutes=2&seed=1' [CONFIG_JSON] > /tmp/global.tsv
//
// Environment: WRONG_EDGE_BACKGROUND=1 also lists in (4) the edges between a partial model of
// an object and one of the background (gt 0): how junk joins an object.

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include "absl/strings/str_cat.h"
#include "dataset/open_dataset.h"
#include "discovery/bound_expression.h"
#include "discovery/registry.h"
#include "pipeline/pipeline.h"

int main(int argc, char** argv) {
  using namespace lrod;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s DATASET [CONFIG_JSON]\n", argv[0]);
    return 2;
  }
  nlohmann::json config = nlohmann::json::object();
  if (argc >= 3) {
    std::ifstream in(argv[2]);
    config = nlohmann::json::parse(in, nullptr, false);
    if (config.is_discarded()) {
      std::fprintf(stderr, "error: %s is not JSON\n", argv[2]);
      return 2;
    }
  }
  auto options = pipeline::OptionsFromJson(config);
  if (!options.ok()) {
    std::fprintf(stderr, "error: %s\n", std::string(options.status().message()).c_str());
    return 2;
  }
  options->keep_partial_models = true;
  auto dataset = OpenDataset(argv[1]);
  if (!dataset.ok()) {
    std::fprintf(stderr, "error: %s\n", std::string(dataset.status().message()).c_str());
    return 1;
  }
  auto run = pipeline::RunPipeline(**dataset, *options);
  if (!run.ok()) {
    std::fprintf(stderr, "error: %s\n", std::string(run.status().message()).c_str());
    return 1;
  }

  // Dominant label of every member candidate (pure: > 80% of its pixels).
  std::map<uint64_t, std::vector<const pipeline::MemberCandidate*>> members_of_frame;
  for (const auto& m : run->members) members_of_frame[m.frame_index].push_back(&m);
  std::map<uint64_t, uint32_t> label_of_candidate;  // pure ones only
  auto labelled = OpenDataset(argv[1]);
  if (!labelled.ok()) return 1;
  (*labelled)->set_image_filter([&](const Frame& f) { return members_of_frame.contains(f.index); });
  for (;;) {
    auto next = (*labelled)->Next();
    if (!next.ok() || !next->has_value()) break;
    const Frame& frame = **next;
    auto it = members_of_frame.find(frame.index);
    if (it == members_of_frame.end() || frame.labels.empty()) continue;
    for (const pipeline::MemberCandidate* m : it->second) {
      std::map<uint32_t, size_t> count;
      for (uint32_t p : m->pixels) {
        ++count[frame.labels.at<uint16_t>(static_cast<int>(p / frame.labels.cols),
                                          static_cast<int>(p % frame.labels.cols))];
      }
      for (const auto& [label, n] : count) {
        if (label != 0 && n * 5 > m->pixels.size() * 4) label_of_candidate[m->id] = label;
      }
    }
  }

  const auto& pms = run->partial_model_list;
  std::map<uint64_t, uint64_t> object_of_pm;
  for (const auto& o : run->objects) {
    for (uint64_t id : o.partial_model_ids) object_of_pm[id] = o.id;
  }
  std::vector<uint32_t> gt(pms.size(), 0);
  std::printf("PM\tindex\tid\tsequence\tcandidates\tpure\tgt\tobject\tcx\tcy\tcz\tex0\tex1\tex2\tobjectness\tlabels\n");
  for (size_t i = 0; i < pms.size(); ++i) {
    std::map<uint32_t, size_t> on;
    size_t pure = 0;
    for (uint64_t c : pms[i].candidate_ids) {
      if (auto it = label_of_candidate.find(c); it != label_of_candidate.end()) {
        ++on[it->second];
        ++pure;
      }
    }
    size_t top = 0;
    for (const auto& [label, n] : on) {
      if (n > top) {
        top = n;
        gt[i] = label;
      }
    }
    // Every label among the pure members (label:count,...): a model that mixes objects.
    std::string labels;
    for (const auto& [label, n] : on) {
      labels += absl::StrCat(labels.empty() ? "" : ",", label, ":", n);
    }
    const auto& f = pms[i].descriptor.features;
    std::printf("PM\t%zu\t%llx\t%llu\t%zu\t%zu\t%u\t%lld\t%.3f\t%.3f\t%.3f\t%.3f\t%.3f\t%.3f\t%.3f\t%s\n", i,
                static_cast<unsigned long long>(pms[i].id),
                static_cast<unsigned long long>(pms[i].sequence_id), pms[i].candidate_ids.size(),
                pure, gt[i],
                object_of_pm.contains(pms[i].id) ? static_cast<long long>(object_of_pm[pms[i].id]) : -1LL,
                f.centroid_world.x(), f.centroid_world.y(), f.centroid_world.z(), f.extent[0],
                f.extent[1], f.extent[2], pms[i].descriptor.objectness, labels.c_str());
  }

  auto theta = discovery::BoundExpression::Parse(options->global.expression,
                                                 discovery::ConstraintRegistry::Builtin(),
                                                 options->global.constraint_options);
  if (!theta.ok()) return 1;
  const std::vector<discovery::BoundExpression> conjuncts = theta->Conjuncts();
  std::printf("PAIR\ta\tb\tgt\tbox_gap");
  for (const auto& c : conjuncts) std::printf("\t%s", c.ToString().c_str());
  std::printf("\n");
  std::map<std::string, int> first_failure;
  auto box = [&](size_t i, Eigen::Vector3f* lo, Eigen::Vector3f* hi) {
    *lo = Eigen::Vector3f::Constant(1e9f);
    *hi = -*lo;
    for (const auto& p : pms[i].model.points) {
      *lo = lo->cwiseMin(p);
      *hi = hi->cwiseMax(p);
    }
  };
  std::vector<discovery::Candidate> nodes;  // as the global step sees them: ids are indices
  for (size_t i = 0; i < pms.size(); ++i) {
    nodes.push_back(pms[i].descriptor);
    nodes.back().id = i;
  }
  // Θglobal's edge between two partial models under the each-factor rule: its weakest conjunct.
  auto direct_edge = [&](size_t a, size_t b) {
    double edge = 1.0;
    for (const auto& c : conjuncts) edge = std::min(edge, c.EdgeProbability(nodes[a], nodes[b], 0.5, nullptr));
    return edge;
  };
  for (size_t i = 0; i < pms.size(); ++i) {
    for (size_t j = i + 1; j < pms.size(); ++j) {
      if (gt[i] == 0 || gt[i] != gt[j]) continue;
      if (object_of_pm.contains(pms[i].id) && object_of_pm.contains(pms[j].id) &&
          object_of_pm.at(pms[i].id) == object_of_pm.at(pms[j].id)) {
        continue;
      }
      Eigen::Vector3f lo_a, hi_a, lo_b, hi_b;
      box(i, &lo_a, &hi_a);
      box(j, &lo_b, &hi_b);
      const float gap = (lo_a - hi_b).cwiseMax(lo_b - hi_a).maxCoeff();
      std::printf("PAIR\t%zu\t%zu\t%u\t%.3f", i, j, gt[i], gap);
      std::string failed;
      for (const auto& c : conjuncts) {
        const double p = c.EdgeProbability(nodes[i], nodes[j], 0.5, nullptr);
        std::printf("\t%.3f", p);
        if (failed.empty() && !(p > 0.5)) failed = c.ToString();
      }
      std::printf("\n");
      ++first_failure[failed.empty() ? "(none: blocking or clustering)" : failed];
    }
  }
  for (const auto& [name, n] : first_failure) std::printf("FIRST_FAIL\t%s\t%d\n", name.c_str(), n);

  // (3) Kept partial models that Θglobal's edge part would join to a dropped one (it failed the
  // node part) that joined no object: parts of something dropped, or objects beside dropped
  // junk.
  std::printf("NEAR_DROPPED\tdropped\tkept\tgt_dropped\tgt_kept\tobject_kept\tcandidates_kept\tedge\n");
  for (size_t d = 0; d < pms.size(); ++d) {
    if (object_of_pm.contains(pms[d].id) || theta->NodeProbability(nodes[d], 0.5, nullptr) > 0.5) continue;
    for (size_t k = 0; k < pms.size(); ++k) {
      if (k == d || !object_of_pm.contains(pms[k].id)) continue;
      const double edge = direct_edge(d, k);
      if (edge <= 0.5) continue;
      std::printf("NEAR_DROPPED\t%zu\t%zu\t%u\t%u\t%llu\t%zu\t%.3f\n", d, k, gt[d], gt[k],
                  static_cast<unsigned long long>(object_of_pm.at(pms[k].id)), pms[k].candidate_ids.size(), edge);
    }
  }

  // (4) Pairs of one object whose partial models lie mostly on different ground-truth objects,
  // with the conjuncts that joined them (one such edge merges two objects under components).
  std::printf("WRONG_EDGE\ta\tb\tgt_a\tgt_b\tobject");
  for (const auto& c : conjuncts) std::printf("\t%s", c.ToString().c_str());
  std::printf("\n");
  const bool with_background = getenv("WRONG_EDGE_BACKGROUND") != nullptr;
  for (size_t i = 0; i < pms.size(); ++i) {
    for (size_t j = i + 1; j < pms.size(); ++j) {
      if (gt[i] == gt[j]) continue;
      if ((gt[i] == 0 || gt[j] == 0) && !with_background) continue;
      if (!object_of_pm.contains(pms[i].id) || !object_of_pm.contains(pms[j].id) ||
          object_of_pm.at(pms[i].id) != object_of_pm.at(pms[j].id)) {
        continue;
      }
      const double edge = direct_edge(i, j);
      if (edge <= 0.5) continue;  // joined through others, not directly
      std::printf("WRONG_EDGE\t%zu\t%zu\t%u\t%u\t%llu", i, j, gt[i], gt[j],
                  static_cast<unsigned long long>(object_of_pm.at(pms[i].id)));
      for (const auto& c : conjuncts) std::printf("\t%.3f", c.EdgeProbability(nodes[i], nodes[j], 0.5, nullptr));
      std::printf("\n");
    }
  }

  // (5) The edges that joined partial models of one ground-truth object directly, with the
  // same columns as (4) and the ratio of their longest dimensions: what a rule against the
  // wrong edges must keep.
  std::printf("RIGHT_EDGE\ta\tb\tgt\tsame_sequence\tsize_ratio");
  for (const auto& c : conjuncts) std::printf("\t%s", c.ToString().c_str());
  std::printf("\n");
  for (size_t i = 0; i < pms.size(); ++i) {
    for (size_t j = i + 1; j < pms.size(); ++j) {
      if (gt[i] == 0 || gt[i] != gt[j] || !object_of_pm.contains(pms[i].id) ||
          !object_of_pm.contains(pms[j].id) || object_of_pm.at(pms[i].id) != object_of_pm.at(pms[j].id)) {
        continue;
      }
      const double edge = direct_edge(i, j);
      if (edge <= 0.5) continue;
      const float a = pms[i].descriptor.features.extent[0];
      const float b = pms[j].descriptor.features.extent[0];
      std::printf("RIGHT_EDGE\t%zu\t%zu\t%u\t%d\t%.2f", i, j, gt[i],
                  pms[i].sequence_id == pms[j].sequence_id ? 1 : 0, std::max(a, b) / std::max(1e-6f, std::min(a, b)));
      for (const auto& c : conjuncts) std::printf("\t%.3f", c.EdgeProbability(nodes[i], nodes[j], 0.5, nullptr));
      std::printf("\n");
    }
  }
  return 0;
}
