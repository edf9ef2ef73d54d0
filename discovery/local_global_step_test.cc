#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <optional>
#include <random>

#include "discovery/global_step.h"
#include "discovery/local_step.h"
#include "discovery/registry.h"

namespace lrod::discovery {
namespace {

// Points on the top and two sides of a box, jittered like a scan.
std::vector<Eigen::Vector3f> BoxPoints(const Eigen::Vector3f& centre, const Eigen::Vector3f& size,
                                       uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  std::vector<Eigen::Vector3f> out;
  for (int i = 0; i < 1500; ++i) {
    out.push_back(centre + Eigen::Vector3f(u(rng) * size.x(), u(rng) * size.y(), size.z() / 2));
    out.push_back(centre + Eigen::Vector3f(u(rng) * size.x(), -size.y() / 2, u(rng) * size.z()));
    out.push_back(centre + Eigen::Vector3f(-size.x() / 2, u(rng) * size.y(), u(rng) * size.z()));
  }
  return out;
}

Candidate MakeCandidate(uint64_t id, uint64_t sequence, double t, const Eigen::Vector3f& centre,
                        const Eigen::Vector3f& size, std::array<uint8_t, 3> color) {
  Candidate c;
  c.id = id;
  c.frame_id = id >> 12;
  c.sequence_id = sequence;
  c.timestamp = t;
  c.points_world = BoxPoints(centre, size, static_cast<uint32_t>(id));
  c.points_camera = c.points_world;
  c.colors.assign(c.points_world.size(), color);
  c.pixels = {static_cast<uint32_t>(id % 1000)};
  c.objectness = 0.9f;  // a box standing free
  ComputeFeatures(c, FeatureOptions::Local());
  return c;
}

constexpr char kExpression[] = "motion & seq & static & size & shape & app & shape3d";

// Two boxes of different colour, seen in `frames` frames of one sequence.
std::vector<Candidate> TwoBoxSequence(uint64_t sequence, int frames, const Eigen::Vector3f& offset) {
  std::vector<Candidate> out;
  for (int f = 0; f < frames; ++f) {
    const uint64_t frame = sequence * 100 + f;
    out.push_back(MakeCandidate(frame << 12, sequence, frame * 0.5, offset + Eigen::Vector3f(0, 0, 0.8f),
                                {0.2f, 0.12f, 0.15f}, {200, 30, 30}));
    out.push_back(MakeCandidate((frame << 12) | 1, sequence, frame * 0.5,
                                offset + Eigen::Vector3f(0.5f, 0, 0.8f), {0.1f, 0.1f, 0.25f},
                                {30, 40, 200}));
  }
  return out;
}

TEST(LocalStep, OnePartialModelPerObjectOfTheSequence) {
  const auto candidates = TwoBoxSequence(3, 5, Eigen::Vector3f::Zero());
  auto theta = BoundExpression::Parse(kExpression, ConstraintRegistry::Builtin());
  ASSERT_TRUE(theta.ok()) << theta.status();
  LocalStepOptions options;
  auto result = RunLocalStep(candidates, *theta, options, FeatureOptions::Global());
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->partial_models.size(), 2u);
  const PartialModel& red = result->partial_models[0];
  EXPECT_EQ(red.id, (uint64_t{3} << 16) | 0);
  EXPECT_EQ(red.sequence_id, 3u);
  ASSERT_EQ(red.candidate_ids.size(), 5u);
  for (uint64_t id : red.candidate_ids) EXPECT_EQ(id & 0xfff, 0u);  // all the red box
  EXPECT_DOUBLE_EQ(red.first_seen, 150.0);
  EXPECT_DOUBLE_EQ(red.last_seen, 152.0);
  EXPECT_FALSE(red.model.empty());
  EXPECT_FALSE(red.descriptor.features.lab_histogram_10.empty());
  // Θ0 has the 45 pairs of the 10 candidates; static rejects every red-blue pair.
  EXPECT_EQ(result->counters.edge["seq"].evaluations, 45u);
  EXPECT_EQ(result->counters.edge["static"].rejections, 25u);
  EXPECT_EQ(result->csg_edges, 20u);
}

TEST(LocalStep, MinClusterSizeDropsSingleSightings) {
  auto candidates = TwoBoxSequence(0, 1, Eigen::Vector3f::Zero());
  auto theta = BoundExpression::Parse(kExpression, ConstraintRegistry::Builtin());
  ASSERT_TRUE(theta.ok());
  auto result = RunLocalStep(candidates, *theta, LocalStepOptions{}, FeatureOptions::Global());
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->clusters, 2u);
  EXPECT_TRUE(result->partial_models.empty());
}

// A box standing in a frame whose table top (z = kTableZ, world = camera frame) is its
// support plane.
constexpr float kTableZ = 0.75f;
Candidate StandingBox(uint64_t frame, uint32_t k, const Eigen::Vector3f& centre, const Eigen::Vector3f& size) {
  Candidate c;
  c.id = (frame << 12) | k;
  c.frame_id = frame;
  c.sequence_id = 1;
  c.points_camera = BoxPoints(centre, size, static_cast<uint32_t>(c.id));
  SupportPlane table;
  table.normal = Eigen::Vector3f::UnitZ();
  table.d = -kTableZ;
  c.support_planes = {table};
  return c;
}

// Clusters of a foot seen in frames [0, 5) and a part seen in frames [first, first +
// part_views) after JoinHoveringParts: how many clusters come out. In the first `board_views`
// of the part's frames the planes also hold a board right under it, which it stands on.
size_t ClustersAfterJoining(const Eigen::Vector3f& foot_centre, const Eigen::Vector3f& foot_size,
                            const Eigen::Vector3f& part_centre, const Eigen::Vector3f& part_size,
                            uint64_t first = 0, int board_views = 0, int part_views = 5,
                            internal::HoveringRules rules = {}) {
  std::vector<Candidate> candidates;
  std::vector<std::vector<uint32_t>> clusters(2);
  for (uint64_t f = 0; f < 5; ++f) {
    clusters[0].push_back(static_cast<uint32_t>(candidates.size()));
    candidates.push_back(StandingBox(f, 0, foot_centre, foot_size));
    if (static_cast<int>(f) >= part_views) continue;
    clusters[1].push_back(static_cast<uint32_t>(candidates.size()));
    Candidate part = StandingBox(first + f, 1, part_centre, part_size);
    if (static_cast<int>(f) < board_views) {
      SupportPlane board;
      board.normal = Eigen::Vector3f::UnitZ();
      board.d = -(part_centre.z() - part_size.z() / 2);
      part.support_planes.push_back(board);
    }
    candidates.push_back(std::move(part));
  }
  const auto joined = internal::JoinHoveringParts(candidates, clusters, rules);
  size_t members = 0;
  for (const auto& cluster : joined) {
    EXPECT_TRUE(std::is_sorted(cluster.begin(), cluster.end()));
    members += cluster.size();
  }
  // Nothing is lost but the part's whole cluster, dropped by rules.drop_flat.
  EXPECT_TRUE(members == candidates.size() ||
              (rules.drop_flat && members == candidates.size() - static_cast<size_t>(part_views)));
  return joined.size();
}

const Eigen::Vector3f kFootCentre(0.0f, 0.0f, kTableZ + 0.01f);  // 16 x 16 x 2 cm
const Eigen::Vector3f kFootSize(0.16f, 0.16f, 0.02f);
const Eigen::Vector3f kHeadSize(0.16f, 0.08f, 0.06f);

TEST(JoinHoveringParts, ALampsHeadJoinsItsFoot) {
  // The head hovers 30 cm above the table, its centre 5 cm off the foot's.
  EXPECT_EQ(ClustersAfterJoining(kFootCentre, kFootSize, {0.05f, 0.0f, kTableZ + 0.33f}, kHeadSize), 1u);
}

TEST(JoinHoveringParts, WhatRestsOnAnotherThingOrStandsBesideItStaysApart) {
  // A mug on a book: its base is 3 cm above the table, it does not hover.
  EXPECT_EQ(ClustersAfterJoining({0.0f, 0.0f, kTableZ + 0.015f}, {0.2f, 0.15f, 0.03f},
                                 {0.0f, 0.0f, kTableZ + 0.08f}, {0.08f, 0.08f, 0.1f}),
            2u);
  // A box on a raised flat stand: it hovers, but touches the stand (no gap).
  EXPECT_EQ(ClustersAfterJoining({0.0f, 0.0f, kTableZ + 0.11f}, kFootSize, {0.0f, 0.0f, kTableZ + 0.15f},
                                 kHeadSize),
            2u);
  // The head beside the foot, not above it.
  EXPECT_EQ(ClustersAfterJoining(kFootCentre, kFootSize, {0.3f, 0.0f, kTableZ + 0.33f}, kHeadSize), 2u);
  // What stands under it is no flat foot (a pot under a missed shelf board's books).
  EXPECT_EQ(ClustersAfterJoining({0.0f, 0.0f, kTableZ + 0.06f}, {0.16f, 0.16f, 0.12f},
                                 {0.0f, 0.0f, kTableZ + 0.33f}, kHeadSize),
            2u);
  // A flat piece hovering: a shelf board the planes missed.
  EXPECT_EQ(ClustersAfterJoining(kFootCentre, kFootSize, {0.0f, 0.0f, kTableZ + 0.3f}, {0.3f, 0.2f, 0.02f}), 2u);
  // Never seen in the same frames.
  EXPECT_EQ(ClustersAfterJoining(kFootCentre, kFootSize, {0.05f, 0.0f, kTableZ + 0.33f}, kHeadSize, 5), 2u);
}

TEST(JoinHoveringParts, AKettlesHandleJoinsTheBodyItArchesOver) {
  // A 16 cm kettle body; its handle bar (12 x 2 x 4 cm, black: a candidate of its own) 2 cm
  // over the lid, held by a post too thin to be seen.
  const Eigen::Vector3f body_centre(0.0f, 0.0f, kTableZ + 0.08f);
  const Eigen::Vector3f body_size(0.16f, 0.16f, 0.16f);
  const Eigen::Vector3f handle_size(0.12f, 0.02f, 0.04f);
  EXPECT_EQ(ClustersAfterJoining(body_centre, body_size, {0.01f, 0.0f, kTableZ + 0.2f}, handle_size), 1u);
  // A box resting on the body touches it: two objects.
  EXPECT_EQ(ClustersAfterJoining(body_centre, body_size, {0.0f, 0.0f, kTableZ + 0.21f}, {0.08f, 0.08f, 0.1f}),
            2u);
  // Further over it than a handle reaches: 8 cm, what stands on a board above a binder.
  EXPECT_EQ(ClustersAfterJoining(body_centre, body_size, {0.01f, 0.0f, kTableZ + 0.26f}, handle_size), 2u);
  // Wider than the body: a piece of a board over it that the planes missed.
  EXPECT_EQ(ClustersAfterJoining(body_centre, body_size, {0.0f, 0.0f, kTableZ + 0.2f}, {0.4f, 0.2f, 0.02f}), 2u);
  // Beside it, not over it.
  EXPECT_EQ(ClustersAfterJoining(body_centre, body_size, {0.2f, 0.0f, kTableZ + 0.2f}, handle_size), 2u);
}

TEST(JoinHoveringParts, APlantsFoliageJoinsThePotItRestsOn) {
  // A 10 cm pot (13 cm wide) under 19 cm of foliage whose visible bottom is 2 cm over the rim.
  const Eigen::Vector3f pot_centre(0.0f, 0.0f, kTableZ + 0.05f);
  const Eigen::Vector3f pot_size(0.13f, 0.13f, 0.1f);
  const Eigen::Vector3f foliage_size(0.19f, 0.19f, 0.12f);
  EXPECT_EQ(ClustersAfterJoining(pot_centre, pot_size, {0.01f, 0.0f, kTableZ + 0.18f}, foliage_size), 1u);
  // Seen from higher up, less of the foliage's underside shows: 6 cm over the rim.
  EXPECT_EQ(ClustersAfterJoining(pot_centre, pot_size, {0.01f, 0.0f, kTableZ + 0.22f}, foliage_size), 1u);
  // Further over it than a top resting on it: 9 cm, what stands on a missed board above.
  EXPECT_EQ(ClustersAfterJoining(pot_centre, pot_size, {0.01f, 0.0f, kTableZ + 0.25f}, foliage_size), 2u);
  // Beside the pot, not over it.
  EXPECT_EQ(ClustersAfterJoining(pot_centre, pot_size, {0.2f, 0.0f, kTableZ + 0.18f}, foliage_size), 2u);
  // A wide flat piece over it is a board the planes missed, not a top.
  EXPECT_EQ(ClustersAfterJoining(pot_centre, pot_size, {0.0f, 0.0f, kTableZ + 0.13f}, {0.4f, 0.2f, 0.02f}), 2u);
  // Seen apart: never in the same frames.
  EXPECT_EQ(ClustersAfterJoining(pot_centre, pot_size, {0.01f, 0.0f, kTableZ + 0.18f}, foliage_size, 5), 2u);
}

TEST(JoinHoveringParts, WhatHoversFlatAndJoinsNothingIsDroppedWhenAsked) {
  const internal::HoveringRules drop{.join = true, .drop_flat = true};
  const Eigen::Vector3f seat_centre(0.0f, 0.3f, kTableZ + 0.45f);  // a chair's seat 45 cm up
  const Eigen::Vector3f seat_size(0.35f, 0.3f, 0.02f);
  // The seat hovers flat over the floor; the foot beside it on the table stays.
  EXPECT_EQ(ClustersAfterJoining(kFootCentre, kFootSize, seat_centre, seat_size, 0, 0, 5, drop), 1u);
  EXPECT_EQ(ClustersAfterJoining(kFootCentre, kFootSize, seat_centre, seat_size), 2u);
  // A box's top face 11.5 cm over the table, its sides no candidates, hovers flat too low for a
  // seat or a board: it stays.
  EXPECT_EQ(ClustersAfterJoining(kFootCentre, kFootSize, {0.0f, 0.3f, kTableZ + 0.115f}, {0.22f, 0.12f, 0.01f},
                                 0, 0, 5, drop),
            2u);
  // A notepad lying on a board that one view in five found touches it: it does not hover.
  EXPECT_EQ(ClustersAfterJoining(kFootCentre, kFootSize, seat_centre, {0.2f, 0.15f, 0.01f}, 0, 1, 5, drop), 2u);
  // What hovers and is not flat (a lamp's head) joins its foot, as without the rule.
  EXPECT_EQ(ClustersAfterJoining(kFootCentre, kFootSize, {0.05f, 0.0f, kTableZ + 0.33f}, kHeadSize, 0, 0, 5, drop),
            1u);
  // Alone in its sequence, the seat goes too.
  std::vector<Candidate> seat_views;
  for (uint64_t f = 0; f < 5; ++f) seat_views.push_back(StandingBox(f, 0, seat_centre, seat_size));
  EXPECT_TRUE(internal::JoinHoveringParts(seat_views, {{0, 1, 2, 3, 4}}, drop).empty());
  EXPECT_EQ(internal::JoinHoveringParts(seat_views, {{0, 1, 2, 3, 4}}).size(), 1u);
  // Without joining, the flat piece is still dropped and the head stays apart.
  const internal::HoveringRules drop_only{.join = false, .drop_flat = true};
  EXPECT_EQ(ClustersAfterJoining(kFootCentre, kFootSize, seat_centre, seat_size, 0, 0, 5, drop_only), 1u);
  EXPECT_EQ(ClustersAfterJoining(kFootCentre, kFootSize, {0.05f, 0.0f, kTableZ + 0.33f}, kHeadSize, 0, 0, 5,
                                 drop_only),
            2u);
}

TEST(JoinHoveringParts, TwoFlatFacesRaisedSideBySideAreOneBody) {
  // A tape dispenser seen from above: the top face of its 5 cm base beside the 2.7 cm roll that
  // stands on the base. The base's sides were no candidate, so neither piece reaches down to
  // the table.
  const Eigen::Vector3f base_top_centre(0.0f, 0.0f, kTableZ + 0.047f);
  const Eigen::Vector3f base_top_size(0.06f, 0.055f, 0.006f);
  const Eigen::Vector3f roll_size(0.056f, 0.056f, 0.027f);
  EXPECT_EQ(ClustersAfterJoining(base_top_centre, base_top_size, {0.0f, 0.057f, kTableZ + 0.0635f}, roll_size),
            1u);
  // Three centimetres apart: two things.
  EXPECT_EQ(ClustersAfterJoining(base_top_centre, base_top_size, {0.0f, 0.087f, kTableZ + 0.0635f}, roll_size),
            2u);
  // Under 3 cm over the table, flat things side by side lie on it (or on a mat) on their own.
  EXPECT_EQ(ClustersAfterJoining({0.0f, 0.0f, kTableZ + 0.015f}, base_top_size,
                                 {0.0f, 0.057f, kTableZ + 0.0235f}, roll_size),
            2u);
  // A piece that reaches down to the table is a thing standing there, and what rests on it
  // stays apart (as a mug 3 cm up on a book, tested above).
  EXPECT_EQ(ClustersAfterJoining({0.0f, 0.0f, kTableZ + 0.025f}, {0.06f, 0.055f, 0.05f},
                                 {0.0f, 0.057f, kTableZ + 0.0635f}, roll_size),
            2u);
  // Never seen together.
  EXPECT_EQ(ClustersAfterJoining(base_top_centre, base_top_size, {0.0f, 0.057f, kTableZ + 0.0635f}, roll_size, 5),
            2u);
}

TEST(JoinHoveringParts, WhatStandsOnABoardSomeViewsMissedStaysApartFromTheBookBeneath) {
  // A bottle on a bookcase's board 30 cm above a book on the shelf below. Seen from about the
  // board's height, the board is a plane in only some views; in the others the bottle seems to
  // hover over the shelf, and the book looks like its foot.
  const Eigen::Vector3f book_centre(0.0f, 0.0f, kTableZ + 0.015f);
  const Eigen::Vector3f book_size(0.19f, 0.14f, 0.03f);
  const Eigen::Vector3f bottle_centre(0.05f, 0.0f, kTableZ + 0.375f);
  const Eigen::Vector3f bottle_size(0.07f, 0.07f, 0.15f);
  EXPECT_EQ(ClustersAfterJoining(book_centre, book_size, bottle_centre, bottle_size, 0, 2), 2u);
  EXPECT_EQ(ClustersAfterJoining(book_centre, book_size, bottle_centre, bottle_size, 0, 1), 2u);
  // No view shows the board: nothing tells the bottle from a lamp's head ...
  EXPECT_EQ(ClustersAfterJoining(book_centre, book_size, bottle_centre, bottle_size, 0, 0), 1u);
  // ... unless it was seen in only two views, both of which could have missed the board.
  EXPECT_EQ(ClustersAfterJoining(book_centre, book_size, bottle_centre, bottle_size, 0, 0, 2), 2u);
  EXPECT_EQ(ClustersAfterJoining(book_centre, book_size, bottle_centre, bottle_size, 0, 0, 3), 1u);
}

TEST(LocalStep, JoinsALampsHeadToItsFootUnlessSwitchedOff) {
  std::vector<Candidate> candidates;
  for (uint64_t f = 0; f < 5; ++f) {
    for (uint32_t k = 0; k < 2; ++k) {
      Candidate c = StandingBox(f, k, k == 0 ? kFootCentre : Eigen::Vector3f(0.05f, 0.0f, kTableZ + 0.33f),
                                k == 0 ? kFootSize : kHeadSize);
      c.timestamp = 0.5 * static_cast<double>(f);
      c.points_world = c.points_camera;
      c.colors.assign(c.points_camera.size(), k == 0 ? std::array<uint8_t, 3>{200, 30, 30}
                                                     : std::array<uint8_t, 3>{30, 40, 200});
      ComputeFeatures(c, FeatureOptions::Local());
      candidates.push_back(std::move(c));
    }
  }
  auto theta = BoundExpression::Parse(kExpression, ConstraintRegistry::Builtin());
  ASSERT_TRUE(theta.ok()) << theta.status();
  LocalStepOptions options;
  auto joined = RunLocalStep(candidates, *theta, options, FeatureOptions::Global());
  ASSERT_TRUE(joined.ok()) << joined.status();
  ASSERT_EQ(joined->partial_models.size(), 1u);
  EXPECT_EQ(joined->partial_models[0].candidate_ids.size(), 10u);
  options.join_hovering_parts = false;
  auto apart = RunLocalStep(candidates, *theta, options, FeatureOptions::Global());
  ASSERT_TRUE(apart.ok()) << apart.status();
  EXPECT_EQ(apart->partial_models.size(), 2u);
  options.drop_hovering_flat_parts = false;
  nlohmann::json j = options;
  EXPECT_FALSE(j.at("join_hovering_parts").get<bool>());
  EXPECT_FALSE(j.get<LocalStepOptions>().join_hovering_parts);
  EXPECT_FALSE(j.at("drop_hovering_flat_parts").get<bool>());
  EXPECT_FALSE(j.get<LocalStepOptions>().drop_hovering_flat_parts);
  EXPECT_TRUE(LocalStepOptions{}.drop_hovering_flat_parts);
}

TEST(GlobalStep, SameObjectsFromTwoVisitsBecomeOneObjectEach) {
  auto theta = BoundExpression::Parse(kExpression, ConstraintRegistry::Builtin());
  ASSERT_TRUE(theta.ok());
  std::vector<PartialModel> partials;
  GlobalStepOptions global;
  for (uint64_t seq : {1, 2}) {
    // The second visit sees the scene 2 cm off (odometry drift).
    const auto candidates = TwoBoxSequence(seq, 4, Eigen::Vector3f(0.02f * (seq - 1), 0, 0));
    auto local = RunLocalStep(candidates, *theta, LocalStepOptions{}, global.Features());
    ASSERT_TRUE(local.ok());
    for (auto& p : local->partial_models) partials.push_back(std::move(p));
  }
  ASSERT_EQ(partials.size(), 4u);
  auto global_theta = BoundExpression::Parse(global.expression, ConstraintRegistry::Builtin(),
                                             global.constraint_options);
  ASSERT_TRUE(global_theta.ok()) << global_theta.status();
  auto result = RunGlobalStep(partials, *global_theta, global);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->objects.size(), 2u);
  for (const ObjectModel& o : result->objects) {
    EXPECT_EQ(o.partial_model_ids.size(), 2u);
    EXPECT_EQ(o.sequence_ids, (std::vector<uint64_t>{1, 2}));
    EXPECT_EQ(o.candidate_ids.size(), 8u);
  }
  EXPECT_EQ(result->objects[0].id, 1u);
  // The red box is 20 cm long and the blue one 25 cm: red's centroid is near x = 0.01.
  EXPECT_NEAR(result->objects[0].centroid.x(), 0.01f, 0.03f);
  EXPECT_NEAR(result->objects[0].size.x(), 0.2f, 0.03f);
  // Blocking: Θstatic's reach (4 cm) leaves only the red pair and the blue pair to look at.
  EXPECT_EQ(result->counters.edge["blocking"].evaluations, 2u);
  EXPECT_EQ(result->counters.edge["blocking"].passes, 2u);
  // Without static there is no reach: the 4 models sorted by size are compared, and the
  // red-blue pairs within the size ratio are rejected on colour.
  global.expression = "size & shape & app & shape3d";
  auto no_static = BoundExpression::Parse(global.expression, ConstraintRegistry::Builtin(), global.constraint_options);
  ASSERT_TRUE(no_static.ok());
  auto appearance = RunGlobalStep(partials, *no_static, global);
  ASSERT_TRUE(appearance.ok());
  EXPECT_GT(appearance->counters.edge["blocking"].rejections, 0u);
  EXPECT_EQ(appearance->counters.edge["blocking"].passes, 2u);
}

// One red box seen in `frames` frames of one sequence at `centre`.
std::vector<Candidate> OneBoxSequence(uint64_t sequence, int frames, const Eigen::Vector3f& centre,
                                      const Eigen::Vector3f& size) {
  std::vector<Candidate> out;
  for (int f = 0; f < frames; ++f) {
    const uint64_t frame = sequence * 100 + f;
    out.push_back(MakeCandidate(frame << 12, sequence, frame * 0.5, centre, size, {200, 30, 30}));
  }
  return out;
}

absl::StatusOr<GlobalStepResult> GlobalOver(const std::vector<std::vector<Candidate>>& sequences,
                                            const GlobalStepOptions& global) {
  auto theta = BoundExpression::Parse(kExpression, ConstraintRegistry::Builtin());
  if (!theta.ok()) return theta.status();
  std::vector<PartialModel> partials;
  for (const auto& candidates : sequences) {
    auto local = RunLocalStep(candidates, *theta, LocalStepOptions{}, global.Features());
    if (!local.ok()) return local.status();
    for (auto& p : local->partial_models) partials.push_back(std::move(p));
  }
  auto global_theta = BoundExpression::Parse(global.expression, ConstraintRegistry::Builtin(),
                                             global.constraint_options);
  if (!global_theta.ok()) return global_theta.status();
  return RunGlobalStep(partials, *global_theta, global);
}

TEST(GlobalStep, LookAlikesInDifferentPlacesStayApart) {
  // Two identical red boxes a metre apart (twins on two counters), each seen on two visits.
  const Eigen::Vector3f size(0.2f, 0.12f, 0.15f);
  const std::vector<std::vector<Candidate>> sequences = {
      OneBoxSequence(1, 3, {0, 0, 0.8f}, size), OneBoxSequence(2, 3, {1.0f, 0, 0.8f}, size),
      OneBoxSequence(3, 3, {0.01f, 0, 0.8f}, size), OneBoxSequence(4, 3, {1.01f, 0, 0.8f}, size)};
  GlobalStepOptions global;
  auto result = GlobalOver(sequences, global);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->objects.size(), 2u);
  EXPECT_EQ(result->objects[0].sequence_ids, (std::vector<uint64_t>{1, 3}));
  EXPECT_EQ(result->objects[1].sequence_ids, (std::vector<uint64_t>{2, 4}));
  // The paper's Eq. 8 alone sees four equal boxes and makes one object of them.
  global.expression = "size & shape & app & shape3d";
  auto appearance_only = GlobalOver(sequences, global);
  ASSERT_TRUE(appearance_only.ok()) << appearance_only.status();
  EXPECT_EQ(appearance_only->objects.size(), 1u);
}

// A plant (green leaves over a red pot), seen whole on one visit and, on the next, only its
// pot (its leaves cut off as another segment): the pot's partial model lies inside the plant's,
// but their colours differ, so app alone keeps them apart. Θglobal joins a partial model that
// lies almost wholly inside another whatever its colours; a blue box 3 cm beside the plant,
// which shares only a boundary layer of cells with it, stays apart.
TEST(GlobalStep, APartSeenAloneJoinsTheWholeWhateverItsColours) {
  const Eigen::Vector3f centre(0, 0, 0.9f), size(0.12f, 0.12f, 0.25f);
  auto candidate = [](uint64_t id, uint64_t sequence, std::vector<Eigen::Vector3f> points,
                      std::vector<std::array<uint8_t, 3>> colors) {
    Candidate c;
    c.id = id;
    c.frame_id = id >> 12;
    c.sequence_id = sequence;
    c.timestamp = static_cast<double>(c.frame_id) * 0.5;
    c.points_world = std::move(points);
    c.points_camera = c.points_world;
    c.colors = std::move(colors);
    c.pixels = {static_cast<uint32_t>(id % 1000)};
    c.objectness = 0.9f;
    ComputeFeatures(c, FeatureOptions::Local());
    return c;
  };
  std::vector<std::vector<Candidate>> sequences(2);
  for (uint64_t sequence : {1, 2}) {
    for (uint64_t f = 0; f < 3; ++f) {
      const uint64_t frame = sequence * 100 + f;
      std::vector<Eigen::Vector3f> points;
      std::vector<std::array<uint8_t, 3>> colors;
      for (const Eigen::Vector3f& p : BoxPoints(centre, size, static_cast<uint32_t>(frame))) {
        const bool pot = p.z() < centre.z() - size.z() / 6;  // the lower third
        if (sequence == 2 && !pot) continue;  // the second visit sees the pot alone
        points.push_back(p);
        colors.push_back(pot ? std::array<uint8_t, 3>{200, 40, 30} : std::array<uint8_t, 3>{40, 160, 50});
      }
      sequences[sequence - 1].push_back(candidate(frame << 12, sequence, std::move(points), std::move(colors)));
    }
  }
  for (const Candidate& c : OneBoxSequence(2, 3, centre + Eigen::Vector3f(0.15f, 0, 0), size)) {
    Candidate blue = c;
    blue.id |= 1;
    blue.colors.assign(blue.points_world.size(), {30, 40, 200});
    ComputeFeatures(blue, FeatureOptions::Local());
    sequences[1].push_back(std::move(blue));
  }
  GlobalStepOptions global;
  auto result = GlobalOver(sequences, global);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->objects.size(), 2u);
  EXPECT_EQ(result->objects[0].sequence_ids, (std::vector<uint64_t>{1, 2}));  // plant and pot
  EXPECT_EQ(result->objects[0].partial_model_ids.size(), 2u);
  EXPECT_EQ(result->objects[1].sequence_ids, (std::vector<uint64_t>{2}));  // the blue box
  // Without the part rule the pot is an object of its own.
  global.expression = "objectness & static & size & shape & app & shape3d";
  auto appearance = GlobalOver(sequences, global);
  ASSERT_TRUE(appearance.ok()) << appearance.status();
  EXPECT_EQ(appearance->objects.size(), 3u);
}

TEST(GlobalStep, WhatLiesOnlyMostlyInsideAModelOfAnotherColourStaysApart) {
  // A white can seen on one visit, and on another the model of a red calendar above it, which
  // drifted and smeared in its sequence (its points fill a slab) and reaches down over most of
  // the can. The part rule (`| static & static & static`) joins a model of another colour only
  // when almost all of it lies inside: above 0.79 of Θstatic with app near 0. Squared, it took
  // 0.71.
  const Eigen::Vector3f slab_centre(0, 0, 1.0f), slab_size(0.3f, 0.25f, 0.12f);
  const Eigen::Vector3f can_size(0.1f, 0.1f, 0.2f);
  const GlobalStepOptions defaults;
  auto local_theta = BoundExpression::Parse(kExpression, ConstraintRegistry::Builtin());
  auto static_theta =
      BoundExpression::Parse("static", ConstraintRegistry::Builtin(), defaults.constraint_options);
  ASSERT_TRUE(local_theta.ok() && static_theta.ok());
  auto sequences_at = [&](float below) {  // how far the can's top lies below the slab's top
    std::vector<std::vector<Candidate>> sequences(2);
    for (int f = 0; f < 3; ++f) {
      Candidate slab = MakeCandidate(uint64_t(100 + f) << 12, 1, (100 + f) * 0.5, slab_centre,
                                     slab_size, {200, 30, 30});
      std::mt19937 rng(100 + f);
      std::uniform_real_distribution<float> u(-0.5f, 0.5f);
      for (Eigen::Vector3f& p : slab.points_world) {
        p = slab_centre + Eigen::Vector3f(u(rng) * slab_size.x(), u(rng) * slab_size.y(), u(rng) * slab_size.z());
      }
      slab.points_camera = slab.points_world;
      ComputeFeatures(slab, FeatureOptions::Local());
      sequences[0].push_back(std::move(slab));
      const Eigen::Vector3f can_centre(0.0f, 0.0f, slab_centre.z() + 0.5f * (slab_size.z() - can_size.z()) - below);
      sequences[1].push_back(MakeCandidate(uint64_t(200 + f) << 12, 2, (200 + f) * 0.5, can_centre,
                                           can_size, {235, 235, 235}));
    }
    return sequences;
  };
  // Where the can reaches out of the slab so far that Θstatic lies between 0.71 and 0.79:
  // squared it passes 0.5, cubed not.
  std::optional<float> below;
  for (float dz = 0.0f; dz < 0.2f && !below; dz += 0.002f) {
    std::vector<PartialModel> models;
    for (const auto& candidates : sequences_at(dz)) {
      auto local = RunLocalStep(candidates, *local_theta, LocalStepOptions{}, defaults.Features());
      ASSERT_TRUE(local.ok()) << local.status();
      ASSERT_EQ(local->partial_models.size(), 1u);
      models.push_back(std::move(local->partial_models[0]));
    }
    const double s = static_theta->EdgeProbability(models[0].descriptor, models[1].descriptor, 0.0, nullptr);
    if (s * s > 0.52 && s * s * s < 0.48) below = dz;
  }
  ASSERT_TRUE(below.has_value()) << "no height puts Θstatic between 0.72 and 0.78";
  auto result = GlobalOver(sequences_at(*below), defaults);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->objects.size(), 2u) << "the can " << *below << " m lower";
  GlobalStepOptions squared;
  squared.expression = "objectness & static & size & shape & (app & shape3d | static & static)";
  auto old_rule = GlobalOver(sequences_at(*below), squared);
  ASSERT_TRUE(old_rule.ok()) << old_rule.status();
  EXPECT_EQ(old_rule->objects.size(), 1u) << "squared, the can joins the calendar";
}

TEST(GlobalStep, BlockingLooksOnlyWithinStaticsReachAndFindsTheSameObjects) {
  // Twins a metre apart, each seen on two visits: alike in size and colour, so size and colour
  // blocking pairs every twin with every other; Θstatic rejects the far pairs, so a Θglobal
  // that requires it never looks at them. !!static is static without a reach (a negation has
  // none): every alike pair is looked at, and the objects must be the same.
  const Eigen::Vector3f size(0.2f, 0.12f, 0.15f);
  const std::vector<std::vector<Candidate>> sequences = {
      OneBoxSequence(1, 3, {0, 0, 0.8f}, size), OneBoxSequence(2, 3, {1.0f, 0, 0.8f}, size),
      OneBoxSequence(3, 3, {0.01f, 0, 0.8f}, size), OneBoxSequence(4, 3, {1.01f, 0, 0.8f}, size)};
  GlobalStepOptions global;
  auto theta = BoundExpression::Parse(global.expression, ConstraintRegistry::Builtin(), global.constraint_options);
  ASSERT_TRUE(theta.ok());
  ASSERT_TRUE(theta->EdgeReach().has_value());
  EXPECT_NEAR(*theta->EdgeReach(), 0.04, 1e-9);  // (1 cell of tolerance + 1) x 2 cm
  auto within_reach = GlobalOver(sequences, global);
  global.expression = "objectness & !!static & size & shape & app & shape3d";
  auto every_pair = GlobalOver(sequences, global);
  ASSERT_TRUE(within_reach.ok() && every_pair.ok());
  ASSERT_EQ(within_reach->objects.size(), 2u);
  ASSERT_EQ(every_pair->objects.size(), within_reach->objects.size());
  for (size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(within_reach->objects[k].partial_model_ids, every_pair->objects[k].partial_model_ids);
  }
  EXPECT_EQ(within_reach->csg_edges, every_pair->csg_edges);
  EXPECT_EQ(within_reach->counters.edge["blocking"].evaluations, 2u);  // each twin's two visits
  EXPECT_EQ(every_pair->counters.edge["blocking"].passes, 6u);        // all four alike
}

TEST(BoundExpression, EdgeReachOfConjunctionsDisjunctionsAndNegations) {
  auto reach = [](const std::string& text) {
    auto e = BoundExpression::Parse(text, ConstraintRegistry::Builtin(),
                                    {{"static", {{"voxel_size", 0.02}, {"tolerance_voxels", 1}}}});
    EXPECT_TRUE(e.ok()) << text;
    return e->EdgeReach();
  };
  EXPECT_NEAR(*reach("static & app"), 0.04, 1e-9);
  EXPECT_NEAR(*reach("static | static"), 0.04, 1e-9);
  EXPECT_FALSE(reach("static | app").has_value());  // app alone can pass a far pair
  EXPECT_FALSE(reach("!static").has_value());
  EXPECT_FALSE(reach("app & shape3d").has_value());
  EXPECT_FALSE(reach("objectness").has_value());
}

TEST(GlobalStep, BlockingPairsModelsAtOnePlaceWhateverTheirSize) {
  // A visit that saw the whole 30 cm box and one that saw only its 12 cm end: the longest sides
  // differ by more than blocking_max_size_ratio, but the models share a place.
  const std::vector<std::vector<Candidate>> sequences = {
      OneBoxSequence(1, 3, {0, 0, 0.8f}, {0.3f, 0.12f, 0.15f}),
      OneBoxSequence(2, 3, {0.09f, 0, 0.8f}, {0.12f, 0.12f, 0.15f})};
  GlobalStepOptions global;
  auto result = GlobalOver(sequences, global);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->objects.size(), 1u);
  EXPECT_EQ(result->objects[0].sequence_ids, (std::vector<uint64_t>{1, 2}));
  EXPECT_EQ(result->counters.edge["blocking"].passes, 1u);
  global.blocking_near_distance = -1.0;  // size and colour alone never compare them
  auto unblocked = GlobalOver(sequences, global);
  ASSERT_TRUE(unblocked.ok());
  EXPECT_EQ(unblocked->objects.size(), 2u);
}

TEST(GlobalStep, PartialCsgOptionsKeepTheStepDefaults) {
  const GlobalStepOptions parsed =
      nlohmann::json{{"csg", {{"p_min", 0.4}}}, {"clustering", {{"seed", 3}}}}.get<GlobalStepOptions>();
  EXPECT_EQ(parsed.csg.p_min, 0.4);
  EXPECT_EQ(parsed.csg.cascade_rule, CsgOptions::CascadeRule::kEachFactor);
  EXPECT_EQ(parsed.clustering.method, "components");
  EXPECT_EQ(parsed.clustering.seed, 3u);
  GlobalStepOptions bad;
  bad.blocking_near_distance = std::numeric_limits<double>::infinity();
  EXPECT_EQ(std::string(bad.Validate().message()), "global.blocking_near_distance must be finite");
}


// Partial models of the two boxes from three visits, with the global step's descriptors.
std::vector<PartialModel> ThreeVisits(const GlobalStepOptions& global) {
  auto theta = BoundExpression::Parse(kExpression, ConstraintRegistry::Builtin());
  EXPECT_TRUE(theta.ok());
  std::vector<PartialModel> partials;
  for (uint64_t seq : {1, 2, 3}) {
    const auto candidates = TwoBoxSequence(seq, 3, Eigen::Vector3f(0.01f * (seq - 1), 0, 0));
    auto local = RunLocalStep(candidates, *theta, LocalStepOptions{}, global.Features());
    EXPECT_TRUE(local.ok());
    for (auto& p : local->partial_models) partials.push_back(std::move(p));
  }
  return partials;
}

TEST(GlobalStep, CompactDescriptorsClusterAsTheFullPartialModels) {
  // colocated reads a box of the points; the others their histograms, FPFH, occupancy and
  // geometry. Without points, each must find what it reads cached.
  for (const std::string& expression : {std::string(kDefaultGlobalExpression),
                                       std::string("colocated & size & app & shape3d")}) {
    SCOPED_TRACE(expression);
    GlobalStepOptions global;
    global.expression = expression;
    global.blocking_near_distance = 0.05;
    std::vector<PartialModel> full = ThreeVisits(global);
    ASSERT_EQ(full.size(), 6u);
    std::vector<PartialModel> compact = full;
    for (PartialModel& p : compact) {
      CompactPartialModel(p, global.Features());
      EXPECT_TRUE(p.model.empty());
      EXPECT_TRUE(p.descriptor.points_world.empty());
      EXPECT_TRUE(p.descriptor.colors.empty());
    }
    auto theta = BoundExpression::Parse(global.expression, ConstraintRegistry::Builtin(),
                                        global.constraint_options);
    ASSERT_TRUE(theta.ok()) << theta.status();
    auto from_full = ClusterPartialModels(full, *theta, global);
    auto from_compact = ClusterPartialModels(compact, *theta, global);
    ASSERT_TRUE(from_full.ok() && from_compact.ok());
    EXPECT_EQ(from_compact->clusters, from_full->clusters);
    EXPECT_EQ(from_compact->clusters.size(), 2u);
    EXPECT_EQ(from_compact->csg_edges, from_full->csg_edges);
    EXPECT_EQ(from_compact->counters.ToJson(), from_full->counters.ToJson());

    // Moving the features out instead of copying them clusters the same, and leaves the
    // descriptors' features empty while keeping the ids and candidate ids.
    std::vector<PartialModel> consumed = compact;
    auto from_moved = ClusterPartialModelsMovingFeatures(consumed, *theta, global);
    ASSERT_TRUE(from_moved.ok()) << from_moved.status();
    EXPECT_EQ(from_moved->clusters, from_full->clusters);
    EXPECT_EQ(from_moved->csg_edges, from_full->csg_edges);
    EXPECT_EQ(from_moved->counters.ToJson(), from_full->counters.ToJson());
    for (size_t i = 0; i < consumed.size(); ++i) {
      EXPECT_FALSE(consumed[i].descriptor.features.geometry_computed);
      EXPECT_TRUE(consumed[i].descriptor.features.fpfh_3mm.descriptors.empty());
      EXPECT_EQ(consumed[i].id, compact[i].id);
      EXPECT_EQ(consumed[i].candidate_ids, compact[i].candidate_ids);
    }
    // With points, the moved-out features are completed from them, as the copying call does.
    std::vector<PartialModel> consumed_full = full;
    auto from_moved_full = ClusterPartialModelsMovingFeatures(consumed_full, *theta, global);
    ASSERT_TRUE(from_moved_full.ok());
    EXPECT_EQ(from_moved_full->clusters, from_full->clusters);
    EXPECT_EQ(from_moved_full->counters.ToJson(), from_full->counters.ToJson());

    // Objects built cluster by cluster are the one-call step's.
    auto whole = RunGlobalStep(full, *theta, global);
    ASSERT_TRUE(whole.ok());
    ASSERT_EQ(whole->objects.size(), from_compact->clusters.size());
    for (size_t k = 0; k < from_compact->clusters.size(); ++k) {
      std::vector<const PartialModel*> members;
      for (uint32_t i : from_compact->clusters[k]) members.push_back(&full[i]);
      const ObjectModel object = BuildObjectModel(members, global);
      EXPECT_EQ(object.partial_model_ids, whole->objects[k].partial_model_ids);
      EXPECT_EQ(object.candidate_ids, whole->objects[k].candidate_ids);
      EXPECT_EQ(object.model.points, whole->objects[k].model.points);
    }
  }
}

TEST(GlobalStep, DescriptorsMissingAFeatureAreCompletedFromTheirPoints) {
  GlobalStepOptions global;
  global.expression = "colocated & app";
  std::vector<PartialModel> partials = ThreeVisits(global);
  auto theta = BoundExpression::Parse(global.expression, ConstraintRegistry::Builtin(),
                                      global.constraint_options);
  ASSERT_TRUE(theta.ok());
  auto expected = ClusterPartialModels(partials, *theta, global);
  ASSERT_TRUE(expected.ok());
  // Written by an older worker: no trimmed box, no mean colour.
  for (PartialModel& p : partials) {
    p.descriptor.features.trimmed_box_fraction = -1.0f;
    p.descriptor.features.mean_lab_computed = false;
    p.descriptor.features.mean_lab.setZero();
  }
  auto completed = ClusterPartialModels(partials, *theta, global);
  ASSERT_TRUE(completed.ok());
  EXPECT_EQ(completed->clusters, expected->clusters);
  EXPECT_EQ(completed->counters.ToJson(), expected->counters.ToJson());
}

TEST(GlobalStep, ThreadsGiveTheSameObjects) {
  GlobalStepOptions global;
  std::vector<PartialModel> partials = ThreeVisits(global);
  auto theta = BoundExpression::Parse(global.expression, ConstraintRegistry::Builtin(),
                                      global.constraint_options);
  ASSERT_TRUE(theta.ok());
  global.threads = 1;
  auto one = RunGlobalStep(partials, *theta, global);
  global.threads = 3;
  auto three = RunGlobalStep(partials, *theta, global);
  ASSERT_TRUE(one.ok() && three.ok());
  ASSERT_EQ(one->objects.size(), 2u);
  ASSERT_EQ(three->objects.size(), one->objects.size());
  for (size_t k = 0; k < one->objects.size(); ++k) {
    EXPECT_EQ(three->objects[k].id, one->objects[k].id);
    EXPECT_EQ(three->objects[k].partial_model_ids, one->objects[k].partial_model_ids);
    EXPECT_EQ(three->objects[k].model.points, one->objects[k].model.points);
  }
  EXPECT_EQ(three->counters.ToJson(), one->counters.ToJson());
  global.threads = -1;
  EXPECT_EQ(global.Validate().message(), "global.threads must be >= 0, got -1");
}

TEST(LocalStep, APartialModelsObjectnessIsItsCandidatesMean) {
  auto candidates = TwoBoxSequence(3, 4, Eigen::Vector3f::Zero());
  const float red_scores[] = {1.0f, 0.8f, 0.6f, 0.2f};
  for (size_t i = 0; i < candidates.size(); i += 2) candidates[i].objectness = red_scores[i / 2];
  auto theta = BoundExpression::Parse(kExpression, ConstraintRegistry::Builtin());
  ASSERT_TRUE(theta.ok());
  auto result = RunLocalStep(candidates, *theta, LocalStepOptions{}, FeatureOptions::Global());
  ASSERT_TRUE(result.ok());
  ASSERT_EQ(result->partial_models.size(), 2u);
  EXPECT_FLOAT_EQ(result->partial_models[0].descriptor.objectness, 0.65f);  // the red box
  EXPECT_FLOAT_EQ(result->partial_models[1].descriptor.objectness, 0.9f);
}

TEST(GlobalStep, PartialModelsOfSurfacePatchesMakeNoObject) {
  GlobalStepOptions global;
  std::vector<PartialModel> partials = ThreeVisits(global);
  // The blue box's partial models scored like a cabinet front cut out by colour.
  for (PartialModel& p : partials) {
    if (p.id & 1) p.descriptor.objectness = 0.5f;
  }
  auto theta = BoundExpression::Parse(global.expression, ConstraintRegistry::Builtin(),
                                      global.constraint_options);
  ASSERT_TRUE(theta.ok());
  auto result = RunGlobalStep(partials, *theta, global);
  ASSERT_TRUE(result.ok());
  ASSERT_EQ(result->objects.size(), 1u);
  for (uint64_t id : result->objects[0].partial_model_ids) EXPECT_EQ(id & 1, 0u);
  EXPECT_EQ(result->counters.node["objectness"].rejections, 3u);
}

TEST(GlobalStep, APartialModelThatFailsTheNodePartJoinsTheObjectItsEdgesAccept) {
  GlobalStepOptions global;
  std::vector<PartialModel> partials = ThreeVisits(global);
  // The red box's second visit scored like a patch of a larger surface (seen against clutter).
  for (PartialModel& p : partials) {
    if (p.sequence_id == 2 && !(p.id & 1)) p.descriptor.objectness = 0.3f;
  }
  auto theta = BoundExpression::Parse(global.expression, ConstraintRegistry::Builtin(),
                                      global.constraint_options);
  ASSERT_TRUE(theta.ok());
  auto joined = RunGlobalStep(partials, *theta, global);
  ASSERT_TRUE(joined.ok()) << joined.status();
  ASSERT_EQ(joined->objects.size(), 2u);
  EXPECT_EQ(joined->objects[0].sequence_ids, (std::vector<uint64_t>{1, 2, 3}));  // red
  EXPECT_EQ(joined->objects[0].candidate_ids.size(), 9u);
  EXPECT_EQ(joined->objects[1].sequence_ids, (std::vector<uint64_t>{1, 2, 3}));  // blue
  EXPECT_EQ(joined->counters.node["objectness"].rejections, 1u);
  global.join_dropped_p_min = 1.0;  // off
  auto apart = RunGlobalStep(partials, *theta, global);
  ASSERT_TRUE(apart.ok()) << apart.status();
  ASSERT_EQ(apart->objects.size(), 2u);
  EXPECT_EQ(apart->objects[0].sequence_ids, (std::vector<uint64_t>{1, 3}));
  EXPECT_EQ(apart->objects[0].candidate_ids.size(), 6u);
}

TEST(GlobalStep, APartialModelThatFailsTheNodePartAndTouchesTwoObjectsJoinsNeither) {
  // Two red boxes 3 cm apart, and a slab that fills the gap between them and failed
  // objectness: Θstatic (one 2 cm cell of slack) puts more than half of the slab at each box
  // (0.53 and 0.82), and only a boundary layer of either box at the other. Joining it to one
  // would pick between two objects.
  const Eigen::Vector3f size(0.2f, 0.12f, 0.15f), piece(0.03f, 0.12f, 0.15f);
  std::vector<Candidate> pieces = OneBoxSequence(3, 3, {0.115f, 0, 0.8f}, piece);
  for (Candidate& c : pieces) c.objectness = 0.3f;
  const std::vector<std::vector<Candidate>> sequences = {
      OneBoxSequence(1, 3, {0, 0, 0.8f}, size), OneBoxSequence(2, 3, {0.23f, 0, 0.8f}, size), pieces};
  GlobalStepOptions global;
  global.expression = "objectness & static";
  global.join_dropped_p_min = 0.5;
  auto result = GlobalOver(sequences, global);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->objects.size(), 2u);
  EXPECT_EQ(result->objects[0].sequence_ids, (std::vector<uint64_t>{1}));
  EXPECT_EQ(result->objects[1].sequence_ids, (std::vector<uint64_t>{2}));
  // With only the right box there, the slab joins it.
  auto one = GlobalOver({sequences[1], sequences[2]}, global);
  ASSERT_TRUE(one.ok()) << one.status();
  ASSERT_EQ(one->objects.size(), 1u);
  EXPECT_EQ(one->objects[0].sequence_ids, (std::vector<uint64_t>{2, 3}));
}

// Three boxes of different colours, seen in 3 frames of one sequence, `drift` off.
std::vector<Candidate> ThreeBoxSequence(uint64_t sequence, const Eigen::Vector3f& drift) {
  std::vector<Candidate> out;
  const std::array<std::array<uint8_t, 3>, 3> colors = {{{200, 30, 30}, {30, 40, 200}, {30, 180, 40}}};
  const std::array<Eigen::Vector3f, 3> centres = {Eigen::Vector3f(0, 0, 0.8f), Eigen::Vector3f(0.5f, 0.1f, 0.8f),
                                                  Eigen::Vector3f(1.0f, -0.1f, 0.85f)};
  const std::array<Eigen::Vector3f, 3> sizes = {Eigen::Vector3f(0.2f, 0.12f, 0.15f), Eigen::Vector3f(0.1f, 0.1f, 0.25f),
                                                Eigen::Vector3f(0.3f, 0.2f, 0.1f)};
  for (int f = 0; f < 3; ++f) {
    const uint64_t frame = sequence * 100 + f;
    for (uint64_t k = 0; k < 3; ++k) {
      out.push_back(MakeCandidate((frame << 12) | k, sequence, frame * 0.5, centres[k] + drift, sizes[k], colors[k]));
    }
  }
  return out;
}

TEST(GlobalStep, RevisitsTheOdometryPutOffJoinTheirFirstVisitsWhereTheyLay) {
  // The second visit's odometry drifted (8, -6) cm: Θstatic keeps every revisit apart until the
  // sequence is shifted back by (-4, 3, 0) cells of 2 cm.
  const std::vector<std::vector<Candidate>> sequences = {ThreeBoxSequence(1, Eigen::Vector3f::Zero()),
                                                         ThreeBoxSequence(2, Eigen::Vector3f(0.08f, -0.06f, 0))};
  GlobalStepOptions global;
  auto aligned = GlobalOver(sequences, global);
  ASSERT_TRUE(aligned.ok()) << aligned.status();
  ASSERT_EQ(aligned->objects.size(), 3u);
  for (const ObjectModel& o : aligned->objects) EXPECT_EQ(o.sequence_ids, (std::vector<uint64_t>{1, 2}));
  EXPECT_EQ(aligned->counters.edge["blocking"].passes, 3u);
  global.sequence_alignment.max_shift = 0.0;  // off
  auto apart = GlobalOver(sequences, global);
  ASSERT_TRUE(apart.ok()) << apart.status();
  // Only the largest box's top still overlaps enough unshifted (0.64).
  ASSERT_EQ(apart->objects.size(), 5u);
  EXPECT_EQ(apart->objects[0].sequence_ids, (std::vector<uint64_t>{1}));
  EXPECT_EQ(apart->objects[1].sequence_ids, (std::vector<uint64_t>{1}));
  EXPECT_EQ(apart->objects[2].sequence_ids, (std::vector<uint64_t>{1, 2}));
  // The revisit is merged where the first visit saw the red box, not half or all of the 10 cm
  // off (which of the two is the reference depends on their points).
  EXPECT_LT((aligned->objects[0].centroid - apart->objects[0].centroid).norm(), 0.03f);
}

TEST(GlobalStepOptions, SequenceAlignmentIsValidatedAndRoundTrips) {
  GlobalStepOptions global;
  global.sequence_alignment.min_agreeing = 0;
  const absl::Status s = global.Validate();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("global.sequence_alignment.min_agreeing must be >= 1, got 0"), std::string::npos)
      << s.message();
  GlobalStepOptions back;
  from_json(nlohmann::json{{"sequence_alignment", {{"max_shift", 0.1}}}}, back);
  EXPECT_DOUBLE_EQ(back.sequence_alignment.max_shift, 0.1);
  EXPECT_EQ(back.sequence_alignment.min_agreeing, 3);  // the rest keep their defaults
  const nlohmann::json j = back;
  EXPECT_DOUBLE_EQ(j.at("sequence_alignment").at("min_overlap").get<double>(), 0.5);
}

TEST(GlobalStepOptions, ConstraintOptionsInJsonMergeIntoTheDefaults) {
  const nlohmann::json j = {{"constraint_options", {{"objectness", {{"min_objectness", 0.7}}},
                                                    {"static", {{"tolerance_voxels", 2}}},
                                                    {"shape3d", nullptr}}}};
  const GlobalStepOptions o = j.get<GlobalStepOptions>();
  EXPECT_EQ(o.constraint_options["app"]["bins"], 10);                 // kept
  EXPECT_EQ(o.constraint_options["objectness"]["min_objectness"], 0.7);  // added
  EXPECT_EQ(o.constraint_options["static"]["voxel_size"], 0.02);      // kept beside the override
  EXPECT_EQ(o.constraint_options["static"]["tolerance_voxels"], 2);
  EXPECT_FALSE(o.constraint_options.contains("shape3d"));             // null removes
}

TEST(GlobalStepOptions, SizeKeepsAWholeMonitorButNoCounterFront) {
  const GlobalStepOptions global;
  auto size = BoundExpression::Parse("size", ConstraintRegistry::Builtin(), global.constraint_options);
  ASSERT_TRUE(size.ok());
  auto local_size = BoundExpression::Parse("size", ConstraintRegistry::Builtin(), nlohmann::json::object());
  ASSERT_TRUE(local_size.ok());
  auto model_of_length = [](float longest) {
    Candidate c;
    c.features.geometry_computed = true;
    c.features.num_points = 1000;
    c.features.extent = Eigen::Vector3f(longest, 0.3f, 0.17f);
    return c;
  };
  const double p_min = global.csg.p_min;
  // A 0.54 m monitor joined to its foot: dropped under the local prior, kept by the global one.
  EXPECT_LT(local_size->NodeProbability(model_of_length(0.545f), p_min, nullptr), p_min);
  EXPECT_GE(size->NodeProbability(model_of_length(0.545f), p_min, nullptr), p_min);
  // A microwave's whole front, or a piece of a counter, stays out.
  EXPECT_LT(size->NodeProbability(model_of_length(0.6f), p_min, nullptr), p_min);
}

TEST(GlobalStepOptions, JoinDroppedPMinLiesInTheUnitIntervalAndRoundTrips) {
  GlobalStepOptions global;
  EXPECT_DOUBLE_EQ(global.join_dropped_p_min, 0.9);
  global.join_dropped_p_min = 1.5;
  const absl::Status s = global.Validate();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("global.join_dropped_p_min must lie in [0, 1], got 1.5"), std::string::npos)
      << s.message();
  global.join_dropped_p_min = 1.0;
  EXPECT_TRUE(global.Validate().ok());
  const nlohmann::json j = global;
  EXPECT_DOUBLE_EQ(j.at("join_dropped_p_min").get<double>(), 1.0);
  GlobalStepOptions back;
  from_json(nlohmann::json{{"join_dropped_p_min", 0.75}}, back);
  EXPECT_DOUBLE_EQ(back.join_dropped_p_min, 0.75);
}

TEST(GlobalStepOptions, RefusesAnAppBinCountWithoutACachedHistogram) {
  GlobalStepOptions global;
  global.constraint_options["app"] = {{"bins", 8}};
  const absl::Status s = global.Validate();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("global.constraint_options.app.bins must be 6 or 10"), std::string::npos)
      << s.message();
  global.constraint_options["app"] = {{"bins", 6}};
  EXPECT_TRUE(global.Validate().ok());
  EXPECT_TRUE(global.Features().lab_histogram_6);
  EXPECT_FALSE(global.Features().lab_histogram_10);
}

}  // namespace
}  // namespace lrod::discovery
