#include "discovery/constraints/colocated.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "discovery/constraints/static.h"
#include "discovery/constraints/test_shapes.h"
#include "discovery/features.h"
#include "discovery/registry.h"

namespace lrod::discovery {
namespace {

using ::testing::HasSubstr;
using testing::CandidateFrom;

// The half of a vertical cylinder's side (radius r, height h, axis through (cx, cy)) that faces
// direction `facing` (radians in the xy plane): what one view of a jar sees.
Candidate HalfCylinder(float cx, float cy, float r, float h, float facing) {
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i <= 60; ++i) {
    const float a = facing - static_cast<float>(M_PI) / 2 + static_cast<float>(M_PI) * i / 60.0f;
    for (int k = 0; k <= 40; ++k) {
      points.emplace_back(cx + r * std::cos(a), cy + r * std::sin(a), h * k / 40.0f);
    }
  }
  return CandidateFrom(points);
}

// An axis-aligned box's surface points on a 5 mm grid: [x0, x1] x [y0, y1] x [0, h].
Candidate SolidBox(float x0, float x1, float y0, float y1, float h) {
  std::vector<Eigen::Vector3f> points;
  for (float x = x0; x <= x1 + 1e-6f; x += 0.005f) {
    for (float y = y0; y <= y1 + 1e-6f; y += 0.005f) {
      for (float z = 0; z <= h + 1e-6f; z += 0.005f) points.emplace_back(x, y, z);
    }
  }
  return CandidateFrom(points);
}

TEST(ColocatedConstraint, FrontAndBackOfOnePotAreOnePlaceThatStaticMisses) {
  const ColocatedConstraint colocated{ColocatedConstraint::Options{}};
  // A pot of radius 10 cm and height 12 cm seen from the south and from the north.
  const Candidate south = HalfCylinder(0, 0, 0.1f, 0.12f, -static_cast<float>(M_PI) / 2);
  const Candidate north = HalfCylinder(0, 0, 0.1f, 0.12f, static_cast<float>(M_PI) / 2);
  EXPECT_GT(colocated.EdgeProbability(south, north), 0.9);
  // Θstatic, as the global step configures it (2 cm cells, 1 cell of slack), sees two surfaces
  // that share only their rims.
  StaticConstraint::Options static_options;
  static_options.tolerance_voxels = 1;
  const StaticConstraint st{static_options};
  EXPECT_LT(st.EdgeProbability(south, north), 0.5);
}

TEST(ColocatedConstraint, NeighboursSixCentimetresApartAreTwoPlaces) {
  const ColocatedConstraint colocated{ColocatedConstraint::Options{}};
  const Candidate a = SolidBox(0.0f, 0.1f, 0.0f, 0.1f, 0.2f);
  const Candidate b = SolidBox(0.16f, 0.26f, 0.0f, 0.1f, 0.2f);  // 6 cm east of a
  EXPECT_DOUBLE_EQ(colocated.EdgeProbability(a, b), 0.0);
  // Boxes at most `margin` (2 cm) apart touch: a gap of 1 cm on x with full overlap on y and z.
  const Candidate c = SolidBox(0.11f, 0.21f, 0.0f, 0.1f, 0.2f);
  EXPECT_DOUBLE_EQ(colocated.EdgeProbability(a, c), 1.0);
}

TEST(ColocatedConstraint, SimilarityIsTheSecondLargestAxisOverlap) {
  ColocatedConstraint::Box a{{0, 0, 0}, {0.1f, 0.1f, 0.1f}};
  ColocatedConstraint::Box b{{0.05f, 0.08f, 0}, {0.15f, 0.18f, 0.1f}};
  // Overlaps x 0.05, y 0.02, z 0.1 of shorter intervals 0.1: r = 0.5, 0.2, 1; with no margin
  // the second largest is 0.5.
  EXPECT_NEAR(ColocatedConstraint::Similarity(a, b, 0.0f), 0.5, 1e-6);
  // With a 1 cm margin: r = 0.06 / 0.11, 0.03 / 0.11, 1.
  EXPECT_NEAR(ColocatedConstraint::Similarity(a, b, 0.01f), 0.06 / 0.11, 1e-6);
  // Flat boxes (zero thickness) that lie in one plane still overlap on that axis.
  ColocatedConstraint::Box flat_a{{0, 0, 0}, {0.1f, 0.1f, 0}};
  ColocatedConstraint::Box flat_b{{0.02f, 0.02f, 0}, {0.12f, 0.12f, 0}};
  EXPECT_NEAR(ColocatedConstraint::Similarity(flat_a, flat_b, 0.0f), 0.8, 1e-6);
}

TEST(ColocatedConstraint, StrayPointsDoNotStretchTheBox) {
  const ColocatedConstraint colocated{ColocatedConstraint::Options{}};
  const Candidate a = SolidBox(0.0f, 0.1f, 0.0f, 0.1f, 0.2f);
  Candidate b = SolidBox(0.3f, 0.4f, 0.0f, 0.1f, 0.2f);
  EXPECT_DOUBLE_EQ(colocated.EdgeProbability(a, b), 0.0);
  // One point of b (a flying pixel) lands inside a: b's trimmed box does not move.
  b.points_world.push_back(Eigen::Vector3f(0.05f, 0.05f, 0.1f));
  EXPECT_DOUBLE_EQ(colocated.EdgeProbability(a, b), 0.0);
  ColocatedConstraint::Options untrimmed;
  untrimmed.trim = 0;
  EXPECT_GT(ColocatedConstraint{untrimmed}.EdgeProbability(a, b), 0.5);
}

TEST(ColocatedConstraint, ReadsTheCachedBoxOfItsTrimWithoutThePoints) {
  const ColocatedConstraint colocated{ColocatedConstraint::Options{}};
  Candidate a = HalfCylinder(0, 0, 0.04f, 0.12f, 0.0f);
  Candidate b = HalfCylinder(0.005f, 0, 0.04f, 0.12f, static_cast<float>(M_PI));
  const double expected = colocated.EdgeProbability(a, b);
  EXPECT_GT(expected, 0.5);
  FeatureOptions cache;
  cache.trimmed_box_fraction = ColocatedConstraint::Options{}.trim;
  for (Candidate* c : {&a, &b}) {
    ComputeFeatures(*c, cache);
    c->points_world.clear();
    c->points_camera.clear();
  }
  EXPECT_DOUBLE_EQ(colocated.EdgeProbability(a, b), expected);
  // A box cached at another trim is not used: without points there is then no box.
  ColocatedConstraint::Options other;
  other.trim = 0.1f;
  EXPECT_DOUBLE_EQ(ColocatedConstraint{other}.EdgeProbability(a, b), 0.0);
}

TEST(ColocatedConstraint, FewerThanThreePointsGiveZero) {
  const ColocatedConstraint colocated{ColocatedConstraint::Options{}};
  const Candidate a = SolidBox(0.0f, 0.1f, 0.0f, 0.1f, 0.2f);
  const Candidate two = CandidateFrom({Eigen::Vector3f(0.05f, 0.05f, 0.1f), Eigen::Vector3f(0, 0, 0)});
  EXPECT_DOUBLE_EQ(colocated.EdgeProbability(a, two), 0.0);
}

TEST(ColocatedConstraint, OptionsAreValidatedAndRegistered) {
  ColocatedConstraint::Options o;
  o.margin = -0.1f;
  EXPECT_THAT(std::string(ColocatedConstraint::Create(o).status().message()), HasSubstr("margin"));
  o = {};
  o.trim = 0.3f;
  EXPECT_THAT(std::string(ColocatedConstraint::Create(o).status().message()), HasSubstr("trim"));
  const ConstraintInfo* info = ConstraintRegistry::Builtin().Find("colocated");
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->kind, ConstraintKind::kEdge);
  EXPECT_TRUE(info->factory({{"margin", 0.05}}).ok());
  const auto bad = info->factory({{"margin", 2.0}});
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("options of constraint 'colocated': margin"));
  EXPECT_FALSE(info->factory({{"margn", 0.05}}).ok());
}

}  // namespace
}  // namespace lrod::discovery
