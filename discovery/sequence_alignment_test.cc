#include "discovery/sequence_alignment.h"

#include <gtest/gtest.h>

#include <random>

#include "discovery/features.h"

namespace lrod::discovery {
namespace {

constexpr float kVoxel = 0.02f;

// A partial-model descriptor: the top and two sides of a box, with the features the alignment
// reads (occupancy on 2 cm cells, geometry).
Candidate BoxNode(uint64_t sequence, const Eigen::Vector3f& centre, const Eigen::Vector3f& size,
                  uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  Candidate c;
  c.sequence_id = sequence;
  for (int i = 0; i < 800; ++i) {
    c.points_world.push_back(centre + Eigen::Vector3f(u(rng) * size.x(), u(rng) * size.y(), size.z() / 2));
    c.points_world.push_back(centre + Eigen::Vector3f(u(rng) * size.x(), -size.y() / 2, u(rng) * size.z()));
    c.points_world.push_back(centre + Eigen::Vector3f(-size.x() / 2, u(rng) * size.y(), u(rng) * size.z()));
  }
  c.features.occupancy = ComputeOccupancy(c.points_world, kVoxel);
  ComputeGeometry(c.points_world, c.features);
  return c;
}

// Three different boxes half a metre apart, seen on a visit that the odometry put `drift` off.
std::vector<Candidate> Visit(uint64_t sequence, const Eigen::Vector3f& drift, uint32_t seed) {
  return {BoxNode(sequence, Eigen::Vector3f(0.0f, 0.0f, 0.8f) + drift, {0.2f, 0.12f, 0.15f}, seed),
          BoxNode(sequence, Eigen::Vector3f(0.5f, 0.1f, 0.8f) + drift, {0.1f, 0.1f, 0.25f}, seed + 1),
          BoxNode(sequence, Eigen::Vector3f(1.0f, -0.1f, 0.85f) + drift, {0.3f, 0.2f, 0.1f}, seed + 2)};
}

// The global step's blocking on size; colour plays no part here.
bool SimilarSize(const std::vector<Candidate>& nodes, uint32_t a, uint32_t b) {
  const float la = nodes[a].features.extent[0], lb = nodes[b].features.extent[0];
  return std::max(la, lb) <= 1.5f * std::min(la, lb);
}

std::vector<SequenceShift> Align(const std::vector<Candidate>& nodes, const SequenceAlignmentOptions& options = {}) {
  return AlignSequences(nodes, kVoxel, 1, options,
                        [&](uint32_t a, uint32_t b) { return SimilarSize(nodes, a, b); });
}

std::vector<Candidate> Concat(std::vector<Candidate> a, const std::vector<Candidate>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(AlignSequences, AVisitTheOdometryPutOffIsShiftedBackOntoTheFirst) {
  const std::vector<Candidate> nodes =
      Concat(Visit(1, Eigen::Vector3f::Zero(), 10), Visit(2, Eigen::Vector3f(0.08f, -0.06f, 0.0f), 20));
  // Unshifted, Θstatic (above 0.5) keeps each revisit from its first visit.
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(OccupancyOverlap(nodes[i].features.occupancy.keys, nodes[3 + i].features.occupancy.keys, 1), 0.5) << i;
  }
  const std::vector<SequenceShift> shifts = Align(nodes);
  ASSERT_EQ(shifts.size(), 1u);
  EXPECT_EQ(shifts[0].sequence_id, 2u);
  EXPECT_EQ(shifts[0].cells, Eigen::Vector3i(-4, 3, 0));
  EXPECT_EQ(shifts[0].supported, 3);
  EXPECT_EQ(shifts[0].supported_unshifted, 0);
  // Shifted, each revisit lies on its first visit as Θstatic sees it.
  for (int i = 0; i < 3; ++i) {
    CandidateFeatures moved = nodes[3 + i].features;
    ShiftWorldFeatures(shifts[0].cells, kVoxel, moved);
    EXPECT_GT(OccupancyOverlap(nodes[i].features.occupancy.keys, moved.occupancy.keys, 1), 0.8) << i;
    EXPECT_NEAR((moved.centroid_world - nodes[i].features.centroid_world).norm(), 0.0f, 0.02f) << i;
  }
}

TEST(AlignSequences, AVisitInPlaceOrTooFewAgreeingModelsStayWhereTheyAre) {
  // No drift: nothing to shift. One cell of drift lies within Θstatic's slack: no shift either.
  EXPECT_TRUE(Align(Concat(Visit(1, Eigen::Vector3f::Zero(), 10), Visit(2, Eigen::Vector3f::Zero(), 20))).empty());
  EXPECT_TRUE(Align(Concat(Visit(1, Eigen::Vector3f::Zero(), 10), Visit(2, Eigen::Vector3f(0.02f, -0.02f, 0), 20))).empty());
  // Only two models of the revisit: two agree, fewer than min_agreeing (3).
  std::vector<Candidate> nodes = Visit(1, Eigen::Vector3f::Zero(), 10);
  std::vector<Candidate> revisit = Visit(2, Eigen::Vector3f(0.08f, -0.06f, 0.0f), 20);
  revisit.pop_back();
  nodes = Concat(nodes, revisit);
  EXPECT_TRUE(Align(nodes).empty());
  SequenceAlignmentOptions two;
  two.min_agreeing = 2;
  const std::vector<SequenceShift> shifts = Align(nodes, two);
  ASSERT_EQ(shifts.size(), 1u);
  EXPECT_EQ(shifts[0].cells, Eigen::Vector3i(-4, 3, 0));
  // Beyond max_shift the drift is not looked for.
  SequenceAlignmentOptions short_reach = two;
  short_reach.max_shift = 0.04;
  EXPECT_TRUE(Align(nodes, short_reach).empty());
  short_reach.max_shift = 0.0;  // off
  EXPECT_TRUE(Align(nodes, short_reach).empty());
}

TEST(AlignSequences, ALookAlikeBesideItsTwinDoesNotMoveAVisit) {
  // The first visit saw the three boxes and a twin of the first 16 cm beside it; on the
  // revisit, (8, -6) cm off, the first box's model lies on the twin when shifted by (-4, -5, 0)
  // cells, but only the drift lays all three on their first visits.
  std::vector<Candidate> nodes = Visit(1, Eigen::Vector3f::Zero(), 10);
  nodes.push_back(BoxNode(1, {0.0f, -0.16f, 0.8f}, {0.2f, 0.12f, 0.15f}, 30));
  nodes = Concat(nodes, Visit(2, Eigen::Vector3f(0.08f, -0.06f, 0.0f), 20));
  CandidateFeatures onto_twin = nodes[4].features;
  ShiftWorldFeatures(Eigen::Vector3i(-4, -5, 0), kVoxel, onto_twin);
  ASSERT_GT(OccupancyOverlap(nodes[3].features.occupancy.keys, onto_twin.occupancy.keys, 1), 0.8);
  const std::vector<SequenceShift> shifts = Align(nodes);
  ASSERT_EQ(shifts.size(), 1u);
  EXPECT_EQ(shifts[0].cells, Eigen::Vector3i(-4, 3, 0));
  EXPECT_EQ(shifts[0].supported, 3);
}

TEST(AlignSequences, ShiftsChainAlongTheStream) {
  // The second visit, (8, -6) cm off, sees the first visit's boxes and three more; the third,
  // (14, -12) cm off, sees only the three more. It is shifted onto where the second visit's
  // shift put them, not where the second visit saw them.
  auto more = [](uint64_t sequence, const Eigen::Vector3f& drift, uint32_t seed) {
    std::vector<Candidate> v = Visit(sequence, drift + Eigen::Vector3f(0.0f, 1.0f, 0.0f), seed);
    for (Candidate& c : v) c.sequence_id = sequence;
    return v;
  };
  const Eigen::Vector3f second(0.08f, -0.06f, 0), third(0.14f, -0.12f, 0);
  const std::vector<Candidate> nodes = Concat(
      Concat(Concat(Visit(1, Eigen::Vector3f::Zero(), 10), Visit(2, second, 20)), more(2, second, 30)),
      more(3, third, 40));
  const std::vector<SequenceShift> shifts = Align(nodes);
  ASSERT_EQ(shifts.size(), 2u);
  EXPECT_EQ(shifts[0].sequence_id, 2u);
  EXPECT_EQ(shifts[0].cells, Eigen::Vector3i(-4, 3, 0));
  EXPECT_EQ(shifts[0].supported, 3);
  EXPECT_EQ(shifts[1].sequence_id, 3u);
  EXPECT_EQ(shifts[1].cells, Eigen::Vector3i(-7, 6, 0));
  EXPECT_EQ(shifts[1].supported_unshifted, 0);
}

TEST(ShiftOccupancyKeys, MovesKeysAsTheirPointsMoveOnBothSidesOfTheOrigin) {
  // Points in the middle of their cells, so that float rounding cannot move them across.
  const std::vector<Eigen::Vector3f> points = {{-0.031f, 0.005f, 1.21f}, {0.51f, -0.73f, -0.011f}, {0.011f, 0.009f, 0.013f}};
  const Eigen::Vector3i shift(-7, 12, 3);
  std::vector<Eigen::Vector3f> moved;
  for (const auto& p : points) moved.push_back(p + shift.cast<float>() * kVoxel);
  std::vector<uint64_t> keys = ComputeOccupancy(points, kVoxel).keys;
  EXPECT_EQ(OccupancyCell(OccupancyKey(points[0], kVoxel)), Eigen::Vector3i(-2, 0, 60));
  ShiftOccupancyKeys(shift, keys);
  EXPECT_EQ(keys, ComputeOccupancy(moved, kVoxel).keys);  // still sorted
  EXPECT_EQ(OccupancyCell(keys[0]) - OccupancyCell(ComputeOccupancy(points, kVoxel).keys[0]), shift);
}

TEST(SequenceAlignmentOptions, RangesAreCheckedAndJsonRoundTrips) {
  SequenceAlignmentOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.max_shift = 1.5;
  EXPECT_NE(o.Validate().message().find("max_shift must lie in [0, 1]"), std::string::npos);
  o = {};
  o.min_agreeing = 0;
  EXPECT_NE(o.Validate().message().find("min_agreeing must be >= 1"), std::string::npos);
  o = {};
  o.min_overlap = 1.0;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.max_shift = 0.3;
  o.min_agreeing = 4;
  o.min_overlap = 0.6;
  const SequenceAlignmentOptions back = nlohmann::json(o).get<SequenceAlignmentOptions>();
  EXPECT_EQ(back.max_shift, 0.3);
  EXPECT_EQ(back.min_agreeing, 4);
  EXPECT_EQ(back.min_overlap, 0.6);
  EXPECT_THROW((void)nlohmann::json({{"max_shfit", 0.1}}).get<SequenceAlignmentOptions>(), nlohmann::json::exception);
}

}  // namespace
}  // namespace lrod::discovery
