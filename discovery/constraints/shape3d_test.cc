#include "discovery/constraints/shape3d.h"

#include <cmath>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "discovery/constraints/test_shapes.h"
#include "discovery/features.h"
#include "discovery/registry.h"

namespace lrod::discovery {
namespace {

using ::testing::HasSubstr;
using testing::CandidateFrom;
using testing::GridPlane;
using testing::SpherePoints;

std::array<float, 33> Unit(int bin) {
  std::array<float, 33> d{};
  d[bin] = 1.0f;
  return d;
}

FpfhSet Set(float voxel_size, std::vector<std::pair<Eigen::Vector3f, std::array<float, 33>>> entries) {
  FpfhSet set;
  set.voxel_size = voxel_size;
  for (const auto& [centre, descriptor] : entries) {
    set.centres.push_back(centre);
    set.descriptors.push_back(descriptor);
  }
  return set;
}

// A: one descriptor e0 at the origin. B: e1 at the origin and e0 one metre away.
void HandCase(Candidate& a, Candidate& b, float voxel_size) {
  FpfhSet& fa = voxel_size == 0.01f ? a.features.fpfh_1cm : a.features.fpfh_3mm;
  FpfhSet& fb = voxel_size == 0.01f ? b.features.fpfh_1cm : b.features.fpfh_3mm;
  fa = Set(voxel_size, {{{0, 0, 0}, Unit(0)}});
  fb = Set(voxel_size, {{{0, 0, 0}, Unit(1)}, {{1, 0, 0}, Unit(0)}});
}

TEST(Shape3dConstraint, HandComputedNearestDescriptors) {
  Candidate a, b;
  HandCase(a, b, 0.01f);
  // A->B: e0 finds e0, 0. B->A: e1 -> e0 is 1, e0 -> e0 is 0: mean 0.5. s = 1 - (0 + 0.5) / 2.
  const Shape3dConstraint shape3d{Shape3dConstraint::Options{}};
  EXPECT_DOUBLE_EQ(shape3d.EdgeProbability(a, b), 0.75);
  EXPECT_DOUBLE_EQ(shape3d.EdgeProbability(b, a), 0.75);
  EXPECT_DOUBLE_EQ(shape3d.EdgeProbability(a, a), 1.0);
}

// The global step keeps only the descriptors Θ3D reads (FpfhOptions::max_descriptors = its
// max_descriptors): the same subset, so the same answers with a fraction of the memory.
TEST(Shape3dConstraint, CappedDescriptorSetsGiveTheSameAnswers) {
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  std::vector<Eigen::Vector3f> sphere = SpherePoints({0.3f, 0.1f, 1.0f}, 0.06f, 6000);
  std::vector<Eigen::Vector3f> plane =
      GridPlane({0.0f, 0.0f, 1.0f}, {0.002f, 0, 0}, {0, 0.002f, 0}, 70, 70);
  for (auto* cloud : {&sphere, &plane}) {
    for (auto& p : *cloud) p += Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
  }
  Shape3dConstraint::Options global;
  global.voxel_size = 0.003f;
  const Shape3dConstraint shape3d{global};
  FpfhOptions all = FpfhOptions::ForVoxelSize(0.003f);
  FpfhOptions capped = all;
  capped.max_descriptors = global.max_descriptors;
  Candidate full_a = CandidateFrom(sphere), full_b = CandidateFrom(plane);
  Candidate small_a = full_a, small_b = full_b;
  full_a.features.fpfh_3mm = ComputeFpfh(sphere, Eigen::Vector3f::Zero(), all);
  full_b.features.fpfh_3mm = ComputeFpfh(plane, Eigen::Vector3f::Zero(), all);
  small_a.features.fpfh_3mm = ComputeFpfh(sphere, Eigen::Vector3f::Zero(), capped);
  small_b.features.fpfh_3mm = ComputeFpfh(plane, Eigen::Vector3f::Zero(), capped);
  const size_t n = full_a.features.fpfh_3mm.descriptors.size();
  ASSERT_GT(n, 4u * 128u);
  ASSERT_EQ(small_a.features.fpfh_3mm.descriptors.size(), 128u);
  ASSERT_EQ(small_a.features.fpfh_3mm.centres.size(), 128u);
  for (size_t k = 0; k < 128; ++k) {
    EXPECT_EQ(small_a.features.fpfh_3mm.descriptors[k], full_a.features.fpfh_3mm.descriptors[k * n / 128]);
    EXPECT_EQ(small_a.features.fpfh_3mm.centres[k], full_a.features.fpfh_3mm.centres[k * n / 128]);
  }
  EXPECT_EQ(shape3d.EdgeProbability(small_a, small_b), shape3d.EdgeProbability(full_a, full_b));
  EXPECT_EQ(shape3d.EdgeProbability(small_a, full_a), 1.0);
  // A set already below the cap is left whole.
  FpfhOptions huge = all;
  huge.max_descriptors = 1 << 20;
  EXPECT_EQ(ComputeFpfh(plane, Eigen::Vector3f::Zero(), huge).descriptors.size(),
            full_b.features.fpfh_3mm.descriptors.size());
  huge.max_descriptors = -1;
  EXPECT_THAT(std::string(huge.Validate().message()), HasSubstr("max_descriptors"));
}

TEST(Shape3dConstraint, SpaceNeighboursPairByPosition) {
  Candidate a, b;
  HandCase(a, b, 0.01f);
  // A->B: the origin's nearest centre in B carries e1: 1. B->A: both map to A's e0: (1 + 0) / 2.
  Shape3dConstraint::Options o;
  o.neighbour = Shape3dConstraint::Neighbour::kSpace;
  EXPECT_DOUBLE_EQ(Shape3dConstraint(o).EdgeProbability(a, b), 1.0 - (1.0 + 0.5) / 2.0);
  EXPECT_DOUBLE_EQ(Shape3dConstraint(o).EdgeProbability(b, a), 0.25);
}

TEST(Shape3dConstraint, VoxelSizeSelectsTheCachedSet) {
  Candidate a, b;
  HandCase(a, b, 0.003f);  // only the 3 mm sets are filled
  a.features.fpfh_1cm = Set(0.01f, {{{0, 0, 0}, Unit(5)}});
  b.features.fpfh_1cm = Set(0.01f, {{{0, 0, 0}, Unit(5)}});
  Shape3dConstraint::Options global;
  global.voxel_size = 0.003f;
  EXPECT_DOUBLE_EQ(Shape3dConstraint(global).EdgeProbability(a, b), 0.75);
  EXPECT_DOUBLE_EQ(Shape3dConstraint(Shape3dConstraint::Options{}).EdgeProbability(a, b), 1.0);
}

TEST(Shape3dConstraint, SameSurfaceScoresHighAPlaneAgainstASphereLower) {
  // Two samplings of one 6 cm sphere in different places, a third elsewhere, and a plane.
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  auto noisy = [&](std::vector<Eigen::Vector3f> points) {
    for (auto& p : points) p += Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
    return CandidateFrom(points);
  };
  Candidate sphere1 = noisy(SpherePoints({0.0f, 0.0f, 1.0f}, 0.06f, 4000));
  Candidate sphere2 = noisy(SpherePoints({0.5f, 0.2f, 1.2f}, 0.06f, 3000));
  Candidate plane = noisy(GridPlane({0.0f, 0.0f, 1.0f}, {0.003f, 0, 0}, {0, 0.003f, 0}, 60, 60));
  const Shape3dConstraint shape3d{Shape3dConstraint::Options{}};
  // Features computed on local copies (slow path) must equal the cached ones.
  const double slow = shape3d.EdgeProbability(sphere1, sphere2);
  EXPECT_FALSE(sphere1.features.fpfh_1cm.voxel_size > 0.0f);  // nothing written back
  for (Candidate* c : {&sphere1, &sphere2, &plane}) ComputeFeatures(*c, FeatureOptions::Local());
  const double same = shape3d.EdgeProbability(sphere1, sphere2);
  EXPECT_DOUBLE_EQ(slow, same);

  EXPECT_DOUBLE_EQ(shape3d.EdgeProbability(sphere1, sphere1), 1.0);
  const double different = shape3d.EdgeProbability(sphere1, plane);
  EXPECT_GT(same, 0.9);
  EXPECT_LT(different, same - 0.1);
  EXPECT_DOUBLE_EQ(different, shape3d.EdgeProbability(plane, sphere1));
}

TEST(Shape3dConstraint, PrunedSearchEqualsBruteForce) {
  // Random histograms; the expected value is the all-pairs chi-squared nearest neighbour.
  std::mt19937 rng(11);
  std::gamma_distribution<float> gamma(0.3f, 1.0f);  // sparse-ish, like FPFH bins
  auto random_set = [&](int n) {
    FpfhSet set;
    set.voxel_size = 0.01f;
    for (int i = 0; i < n; ++i) {
      std::array<float, 33> d;
      float sum = 0.0f;
      for (float& v : d) sum += (v = gamma(rng));
      for (float& v : d) v /= sum;
      set.descriptors.push_back(d);
      set.centres.push_back(Eigen::Vector3f(i, 0, 0));
    }
    return set;
  };
  Candidate a, b;
  a.features.fpfh_1cm = random_set(70);
  b.features.fpfh_1cm = random_set(90);
  // Near-ties, where float rounding could pick the wrong nearest: copies of a's descriptors in
  // b, exact and with one bin nudged by one float step either way.
  for (int i = 0; i < 20; ++i) {
    std::array<float, 33> d = a.features.fpfh_1cm.descriptors[i];
    b.features.fpfh_1cm.descriptors.push_back(d);
    d[i % 33] = std::nextafter(d[i % 33], 1.0f);
    b.features.fpfh_1cm.descriptors.push_back(d);
    d[(i + 5) % 33] = std::nextafter(d[(i + 5) % 33], 0.0f);
    b.features.fpfh_1cm.descriptors.push_back(d);
  }
  b.features.fpfh_1cm.centres.resize(b.features.fpfh_1cm.descriptors.size(), Eigen::Vector3f::Zero());
  auto mean_nearest = [](const FpfhSet& from, const FpfhSet& to) {
    double total = 0.0;
    for (const auto& x : from.descriptors) {
      double best = 1e9;
      for (const auto& y : to.descriptors) best = std::min(best, ChiSquaredDistance(x, y));
      total += best;
    }
    return total / from.descriptors.size();
  };
  const double expected = 1.0 - 0.5 * (mean_nearest(a.features.fpfh_1cm, b.features.fpfh_1cm) +
                                       mean_nearest(b.features.fpfh_1cm, a.features.fpfh_1cm));
  Shape3dConstraint::Options all;
  all.max_descriptors = 0;
  // The same double, not merely close: the float search only picks whom to compute exactly.
  EXPECT_EQ(Shape3dConstraint(all).EdgeProbability(a, b), expected);
  EXPECT_EQ(Shape3dConstraint(all).EdgeProbability(b, a), expected);
}

TEST(Shape3dConstraint, MaxDescriptorsTakesAnEvenlySpreadSubset) {
  Candidate a, b;
  a.features.fpfh_1cm = Set(0.01f, {{{0, 0, 0}, Unit(0)}, {{1, 0, 0}, Unit(1)},
                                    {{2, 0, 0}, Unit(2)}, {{3, 0, 0}, Unit(3)}});
  b.features.fpfh_1cm = Set(0.01f, {{{0, 0, 0}, Unit(0)}, {{2, 0, 0}, Unit(2)}});
  Shape3dConstraint::Options o;
  o.max_descriptors = 0;  // all: A->B (0 + 1 + 0 + 1) / 4, B->A 0
  EXPECT_DOUBLE_EQ(Shape3dConstraint(o).EdgeProbability(a, b), 0.75);
  o.max_descriptors = 2;  // A uses its descriptors 0 and 2, which B has
  EXPECT_DOUBLE_EQ(Shape3dConstraint(o).EdgeProbability(a, b), 1.0);
}

TEST(Shape3dConstraint, NoDescriptorsMeansZero) {
  const Shape3dConstraint shape3d{Shape3dConstraint::Options{}};
  Candidate a, b;
  HandCase(a, b, 0.01f);
  Candidate empty;
  empty.features.fpfh_1cm.voxel_size = 0.01f;  // computed, and nothing found
  EXPECT_EQ(shape3d.EdgeProbability(a, empty), 0.0);
  EXPECT_EQ(shape3d.EdgeProbability(Candidate{}, Candidate{}), 0.0);
}

TEST(Shape3dOptions, ValidationJsonAndRegistry) {
  Shape3dConstraint::Options o;
  o.voxel_size = -0.01f;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("voxel_size"));
  o = Shape3dConstraint::Options{};
  o.min_similarity = -0.5f;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("min_similarity"));
  o = Shape3dConstraint::Options{};
  o.max_descriptors = -1;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("max_descriptors"));
  o = Shape3dConstraint::Options{};
  o.voxel_size = 0.003f;
  o.max_descriptors = 0;
  o.neighbour = Shape3dConstraint::Neighbour::kSpace;
  const nlohmann::json j = o;
  EXPECT_EQ(j.at("neighbour"), "space");
  EXPECT_EQ(nlohmann::json(j.get<Shape3dConstraint::Options>()), j);

  const ConstraintInfo* info = ConstraintRegistry::Builtin().Find("shape3d");
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->kind, ConstraintKind::kEdge);
  EXPECT_EQ(info->cost, 100.0);
  const auto bad = info->factory({{"neighbour", "nearest"}});
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("options of constraint 'shape3d'"));
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("neighbour must be"));
}

}  // namespace
}  // namespace lrod::discovery
