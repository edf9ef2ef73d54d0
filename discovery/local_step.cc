#include "discovery/local_step.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "discovery/constraints/options_json.h"
#include "discovery/constraints/support.h"
#include "discovery/disjoint_sets.h"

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
       {"min_cluster_size", o.min_cluster_size},
       {"join_hovering_parts", o.join_hovering_parts},
       {"drop_hovering_flat_parts", o.drop_hovering_flat_parts}};
}

void from_json(const nlohmann::json& j, LocalStepOptions& o) {
  CheckOptionFields(j, {"expression", "constraint_options", "csg", "clustering", "models", "min_cluster_size",
                        "join_hovering_parts", "drop_hovering_flat_parts"});
  o.expression = j.value("expression", o.expression);
  if (j.contains("constraint_options")) o.constraint_options = j.at("constraint_options");
  if (j.contains("csg")) o.csg = j.at("csg").get<CsgOptions>();
  if (j.contains("clustering")) o.clustering = j.at("clustering").get<ClusterOptions>();
  if (j.contains("models")) o.models = j.at("models").get<ModelOptions>();
  o.min_cluster_size = j.value("min_cluster_size", o.min_cluster_size);
  o.join_hovering_parts = j.value("join_hovering_parts", o.join_hovering_parts);
  o.drop_hovering_flat_parts = j.value("drop_hovering_flat_parts", o.drop_hovering_flat_parts);
}

namespace internal {
namespace {

// How one candidate stands: from its frame's horizontal support under Θsupport's rule.
struct Standing {
  bool on_support = false;
  float base_above_support = 0.0f;         // metres
  Eigen::Vector3f up_world = Eigen::Vector3f::Zero();
};

// At most this many points of a candidate are looked at: quantiles need no more.
constexpr size_t kSampledPoints = 400;

// A sample of a candidate's points in both frames. Candidates in the pipeline may hold
// camera-frame points only (see MergeCandidates).
struct SampledPoints {
  std::vector<Eigen::Vector3f> camera;
  std::vector<Eigen::Vector3f> world;
};

SampledPoints SampleOf(const Candidate& c) {
  const bool have_camera = !c.points_camera.empty();
  const std::vector<Eigen::Vector3f>& points = have_camera ? c.points_camera : c.points_world;
  const Eigen::Isometry3f pose = c.pose.cast<float>();
  const Eigen::Isometry3f inverse = pose.inverse();
  SampledPoints out;
  const size_t stride = std::max<size_t>(1, points.size() / kSampledPoints);
  for (size_t i = 0; i < points.size(); i += stride) {
    const Eigen::Vector3f& p = points[i];
    if (!p.allFinite()) continue;
    out.camera.push_back(have_camera ? p : Eigen::Vector3f(inverse * p));
    out.world.push_back(have_camera ? Eigen::Vector3f(pose * p) : p);
  }
  return out;
}

float Quantile(std::vector<float> v, float q) {
  if (v.empty()) return 0.0f;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(std::floor(q * v.size())));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// On the nearest horizontal support below (the lowest base) that Θsupport's defaults accept.
Standing StandingOf(const Candidate& c, const std::vector<Eigen::Vector3f>& camera) {
  Standing s;
  const SupportOptions support;
  std::vector<float> heights;
  for (const SupportPlane& plane : c.support_planes) {
    if (plane.vertical) continue;
    const std::optional<float> base = SupportBase(plane, camera, support, heights);
    if (!base.has_value() || (s.on_support && *base >= s.base_above_support)) continue;
    s.on_support = true;
    s.base_above_support = *base;
    s.up_world = (c.pose.linear().cast<float>() * plane.normal).normalized();
  }
  return s;
}

float Median(std::vector<float> v) { return Quantile(std::move(v), 0.5f); }

}  // namespace

std::vector<std::vector<uint32_t>> JoinHoveringParts(std::span<const Candidate> candidates,
                                                     std::vector<std::vector<uint32_t>> clusters,
                                                     HoveringRules rules) {
  constexpr float kMinHover = 0.05f;       // a base this far above the support hovers
  constexpr float kMinGap = 0.02f;         // the foot ends this far below it: not touching
  constexpr float kMaxGap = 0.5f;          // ... and within Θsupport's reach
  constexpr float kMaxFootHeight = 0.03f;  // a foot is flat; what hovers is not
  constexpr float kMinHandleGap = 0.015f;  // a handle's bottom this far over its body's top
                                           // (quantiles: a kettle's 4 cm measure about 2) ...
  constexpr float kMaxHandleGap = 0.05f;   // ... and at most this far (a binder on a board
                                           // stood 9 cm over one on the shelf below)
  constexpr float kMaxCapGap = 0.08f;      // a wide top's visible bottom at most this far over
                                           // what it rests on (a plant's foliage over its
                                           // pot's rim: 0-3 cm in the kitchen, up to 6.6 cm
                                           // seen from higher over an office desk)
  constexpr float kMaxTouchingShare = 0.1f;  // of its views on a support, at most this many touch it
  constexpr size_t kMinHoveringViews = 3;    // ... of which two could both have missed the board
  // A flat piece this high over its support is a seat or a board; lower, it may be the top face
  // of a box whose sides were no candidates (office seed 5's tissue box, 11.5 cm).
  constexpr float kMinFlatHover = 0.25f;
  // Flat pieces raised this far over their support, few of whose views reach down to it, are
  // faces of a body whose sides were no candidates (a tape dispenser's base top and its roll).
  constexpr float kMinLift = 0.03f;
  constexpr float kMaxLift = 0.10f;
  constexpr float kMaxFaceGap = 0.01f;  // such faces touch: their footprints and heights meet
  constexpr float kMaxReachingDownShare = 0.25f;  // of its views on a support, at most these
                                                  // reach down under kMinLift
  const size_t n = clusters.size();
  if (n == 0 || (n == 1 && !rules.drop_flat)) return clusters;  // nothing to join
  std::vector<std::vector<Eigen::Vector3f>> world(candidates.size());
  std::vector<Standing> standing(candidates.size());
  Eigen::Vector3f up_sum = Eigen::Vector3f::Zero();
  for (const auto& cluster : clusters) {
    for (uint32_t i : cluster) {
      SampledPoints sample = SampleOf(candidates[i]);
      standing[i] = StandingOf(candidates[i], sample.camera);
      world[i] = std::move(sample.world);
      if (standing[i].on_support) up_sum += standing[i].up_world;
    }
  }
  if (up_sum.norm() < 1e-3f) return clusters;
  const Eigen::Vector3f up = up_sum.normalized();
  auto across = [&](const Eigen::Vector3f& p) -> Eigen::Vector3f { return p - up.dot(p) * up; };

  struct Part {
    bool hovers = false;
    float bottom = 0.0f, top = 0.0f;  // along up, world frame
    Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // across up
    float radius = 0.0f;
    float hover = 0.0f;  // median height of its bases over their supports
    bool lifted = false;  // raised a little over its support, reaching down in few views
    std::vector<uint64_t> frames;  // ascending, distinct
  };
  std::vector<Part> parts(n);
  for (size_t k = 0; k < n; ++k) {
    Part& part = parts[k];
    std::vector<float> bases, bottoms, tops;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    size_t count = 0;
    for (uint32_t i : clusters[k]) {
      if (standing[i].on_support) bases.push_back(standing[i].base_above_support);
      std::vector<float> along;
      for (const Eigen::Vector3f& p : world[i]) {
        along.push_back(up.dot(p));
        sum += across(p).cast<double>();
        ++count;
      }
      if (!along.empty()) {
        bottoms.push_back(Quantile(along, 0.05f));
        tops.push_back(Quantile(along, 0.95f));
      }
      part.frames.push_back(candidates[i].frame_id);
    }
    std::sort(part.frames.begin(), part.frames.end());
    part.frames.erase(std::unique(part.frames.begin(), part.frames.end()), part.frames.end());
    if (count == 0) continue;
    part.centre = (sum / static_cast<double>(count)).cast<float>();
    std::vector<float> distances;
    for (uint32_t i : clusters[k]) {
      for (const Eigen::Vector3f& p : world[i]) distances.push_back((across(p) - part.centre).norm());
    }
    part.radius = Quantile(distances, 0.9f);
    part.bottom = Median(bottoms);
    part.top = Median(tops);
    // Seen standing on a plane in more than a few views, it rests on a board that the other
    // views' planes missed (seen edge-on, or from below): a lamp's head never touches one.
    const bool on_supports = 2 * bases.size() >= clusters[k].size() && bases.size() >= kMinHoveringViews;
    // Whether at most `share` of the bases lie under `height`.
    auto few_under = [&](float height, float share) {
      const auto under = std::count_if(bases.begin(), bases.end(), [&](float b) { return b < height; });
      return static_cast<float>(under) <= share * static_cast<float>(bases.size());
    };
    part.hover = Median(bases);
    part.hovers = on_supports && part.hover >= kMinHover && few_under(kMinHover, kMaxTouchingShare);
    part.lifted = on_supports && part.hover >= kMinLift && part.hover <= kMaxLift &&
                  few_under(kMinLift, kMaxReachingDownShare);
  }
  auto shared_frames = [](const Part& a, const Part& b) {
    size_t shared = 0;
    for (size_t i = 0, j = 0; i < a.frames.size() && j < b.frames.size();) {
      if (a.frames[i] == b.frames[j]) {
        ++shared, ++i, ++j;
      } else if (a.frames[i] < b.frames[j]) {
        ++i;
      } else {
        ++j;
      }
    }
    return shared;
  };
  // The nearest cluster beneath `u` whose top lies [min_gap, max_gap] below its bottom, over
  // whose radius u's centre lies, seen in at least half the frames of the one of the two seen
  // in fewer, and that `accept` takes; -1 if none.
  auto nearest_beneath = [&](size_t u, float min_gap, float max_gap, auto accept) {
    int best = -1;
    float best_gap = max_gap;
    for (size_t l = 0; l < n; ++l) {
      if (l == u || clusters[l].size() < 2 || parts[l].frames.empty() || !accept(parts[l])) continue;
      const float gap = parts[u].bottom - parts[l].top;
      if (gap < min_gap || gap > best_gap) continue;
      if ((parts[u].centre - parts[l].centre).norm() > parts[l].radius) continue;
      const size_t fewer = std::min(parts[u].frames.size(), parts[l].frames.size());
      if (2 * shared_frames(parts[u], parts[l]) < fewer) continue;
      best = static_cast<int>(l);
      best_gap = gap;
    }
    return best;
  };
  auto flat = [&](const Part& p) { return p.top - p.bottom <= kMaxFootHeight; };
  std::vector<uint8_t> board(n, 0);
  DisjointSets sets(n);
  for (size_t u = 0; u < n; ++u) {
    if (!parts[u].hovers || clusters[u].size() < 2) continue;
    // Hovering flat and high, it is a seat or a missed board, unless it joins something.
    board[u] = flat(parts[u]) && parts[u].hover >= kMinFlatHover;
    if (!rules.join) continue;
    // What hovers a little over a body that stands, no wider than it and centred over it,
    // arches over it from a side: a kettle's handle on its post.
    const int body = nearest_beneath(u, kMinHandleGap, kMaxHandleGap, [&](const Part& l) {
      return !l.hovers && !flat(l) && parts[u].radius <= l.radius;
    });
    if (body >= 0) {
      sets.Union(static_cast<uint32_t>(u), static_cast<uint32_t>(body));
      continue;
    }
    // A flat piece that hovers stands on no foot: it is a piece of a shelf board the frame's
    // planes missed, or furniture.
    if (flat(parts[u])) continue;
    // What hovers just over a body that stands, wider than it and centred over it, is its top
    // resting on it: a plant's foliage on its pot. Seen from above, the top's underside is
    // hidden, so its visible bottom lies up to a few centimetres over the body's rim. A thing
    // resting on a wider one (a mug on a box) is narrower than it and stays apart.
    const int stem = nearest_beneath(u, 0.0f, kMaxCapGap, [&](const Part& l) {
      return !l.hovers && !flat(l) && parts[u].radius > l.radius;
    });
    if (stem >= 0) {
      sets.Union(static_cast<uint32_t>(u), static_cast<uint32_t>(stem));
      continue;
    }
    const int foot = nearest_beneath(u, kMinGap, kMaxGap, flat);
    if (foot >= 0) sets.Union(static_cast<uint32_t>(u), static_cast<uint32_t>(foot));
  }
  // Two flat faces raised over the support side by side, seen together, belong to one body.
  auto raised_face = [&](size_t k) {
    return rules.join && parts[k].lifted && flat(parts[k]) && clusters[k].size() >= 2;
  };
  for (size_t u = 0; u < n; ++u) {
    if (!raised_face(u)) continue;
    for (size_t l = u + 1; l < n; ++l) {
      if (!raised_face(l)) continue;
      const size_t fewer = std::min(parts[u].frames.size(), parts[l].frames.size());
      if (2 * shared_frames(parts[u], parts[l]) < fewer) continue;
      if ((parts[u].centre - parts[l].centre).norm() > parts[u].radius + parts[l].radius + kMaxFaceGap) continue;
      if (parts[u].bottom > parts[l].top + kMaxFaceGap || parts[l].bottom > parts[u].top + kMaxFaceGap) continue;
      sets.Union(static_cast<uint32_t>(u), static_cast<uint32_t>(l));
    }
  }
  std::vector<std::vector<uint32_t>> joined;
  std::vector<int> slot(n, -1);
  std::vector<int> set_size(n, 0);
  for (size_t k = 0; k < n; ++k) ++set_size[sets.Find(static_cast<uint32_t>(k))];
  for (size_t k = 0; k < n; ++k) {
    const uint32_t root = sets.Find(static_cast<uint32_t>(k));
    // Joined to nothing, a flat piece that hovers is furniture or a board: no object.
    if (rules.drop_flat && board[k] && set_size[root] == 1) continue;
    if (slot[root] < 0) {
      slot[root] = static_cast<int>(joined.size());
      joined.emplace_back();
    }
    auto& into = joined[slot[root]];
    into.insert(into.end(), clusters[k].begin(), clusters[k].end());
  }
  for (auto& cluster : joined) std::sort(cluster.begin(), cluster.end());
  return joined;
}

}  // namespace internal

absl::StatusOr<LocalStepResult> RunLocalStep(std::span<const Candidate> candidates,
                                             const BoundExpression& theta,
                                             const LocalStepOptions& options,
                                             const FeatureOptions& global_features) {
  LocalStepResult result;
  const auto csg_start = std::chrono::steady_clock::now();
  const Csg graph = BuildCsgPlanned(candidates, theta, options.csg, &result.counters);
  result.csg_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - csg_start).count();
  result.csg_nodes = graph.num_nodes();
  result.csg_edges = graph.num_edges();
  LROD_ASSIGN_OR_RETURN(std::vector<std::vector<uint32_t>> clusters,
                        ClusterCsg(graph, options.clustering));
  result.clusters = clusters.size();
  if (options.join_hovering_parts || options.drop_hovering_flat_parts) {
    clusters = internal::JoinHoveringParts(candidates, std::move(clusters),
                                           {.join = options.join_hovering_parts,
                                            .drop_flat = options.drop_hovering_flat_parts});
  }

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
