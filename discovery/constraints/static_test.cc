#include "discovery/constraints/static.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "discovery/constraints/test_shapes.h"
#include "discovery/features.h"
#include "discovery/registry.h"

namespace lrod::discovery {
namespace {

using ::testing::HasSubstr;
using testing::CandidateFrom;

// A box of nx x ny x nz cells of 2 cm starting at cell (x0, 0, 0), two points in each cell.
Candidate CellBox(int x0, int nx, int ny, int nz) {
  std::vector<Eigen::Vector3f> points;
  for (int i = x0; i < x0 + nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      for (int k = 0; k < nz; ++k) {
        const Eigen::Vector3f centre = (Eigen::Vector3f(i, j, k) + Eigen::Vector3f::Constant(0.5f)) * 0.02f;
        points.push_back(centre + Eigen::Vector3f::Constant(0.004f));
        points.push_back(centre - Eigen::Vector3f::Constant(0.004f));
      }
    }
  }
  return CandidateFrom(points);
}

TEST(StaticConstraint, OverlapOfBoxesWithKnownCellCounts) {
  const StaticConstraint st{StaticConstraint::Options{}};  // 2 cm cells
  const Candidate a = CellBox(0, 10, 10, 2);   // 200 cells
  const Candidate b = CellBox(5, 10, 10, 2);   // 200 cells, 100 shared
  const Candidate c = CellBox(20, 10, 10, 2);  // disjoint
  const Candidate inner = CellBox(2, 3, 3, 1);  // 9 cells, all inside a
  EXPECT_DOUBLE_EQ(st.Overlap(a, a), 1.0);
  EXPECT_DOUBLE_EQ(st.Overlap(a, b), 0.5);
  EXPECT_DOUBLE_EQ(st.Overlap(a, c), 0.0);
  EXPECT_DOUBLE_EQ(st.Overlap(a, inner), 1.0);  // divided by the smaller set
  EXPECT_DOUBLE_EQ(st.EdgeProbability(a, b), 0.5);
  EXPECT_DOUBLE_EQ(st.EdgeProbability(b, a), st.EdgeProbability(a, b));
}

TEST(StaticConstraint, MinOverlapZeroesSmallOverlaps) {
  const Candidate a = CellBox(0, 10, 10, 2);
  const Candidate touching = CellBox(9, 10, 10, 2);  // 20 of 200 cells shared: s = 0.1
  const StaticConstraint st{StaticConstraint::Options{}};  // min_overlap 0.1: s must exceed it
  EXPECT_DOUBLE_EQ(st.Overlap(a, touching), 0.1);
  EXPECT_EQ(st.EdgeProbability(a, touching), 0.0);
  StaticConstraint::Options o;
  o.min_overlap = 0.05f;
  EXPECT_DOUBLE_EQ(StaticConstraint(o).EdgeProbability(a, touching), 0.1);
}

TEST(StaticConstraint, VoxelSizeChangesTheGrid) {
  // With 4 cm cells the boxes of 2 cm cells at x 0..9 and 5..14 become 5 and 5 columns of
  // 4 cm, offset by 2.5 of them: cells x 0..4 and 2..7 (x = 5 * 2 cm = 10 cm is cell 2).
  StaticConstraint::Options o;
  o.voxel_size = 0.04f;
  const StaticConstraint st{o};
  const Candidate a = CellBox(0, 10, 10, 2), b = CellBox(5, 10, 10, 2);
  // a: x cells 0..4, y 0..4, z 0 -> 25 cells; b: x cells 2..7 -> 30 cells; shared x 2..4: 15.
  EXPECT_DOUBLE_EQ(st.Overlap(a, b), 15.0 / 25.0);
}

TEST(StaticConstraint, ReadsCachedOccupancyOfTheSameVoxelSize) {
  Candidate a = CellBox(0, 10, 10, 2), b = CellBox(5, 10, 10, 2);
  FeatureOptions only_occupancy;
  only_occupancy.lab_histogram_6 = false;
  only_occupancy.fpfh_local = false;
  only_occupancy.geometry = false;
  ComputeFeatures(a, only_occupancy);
  ComputeFeatures(b, only_occupancy);
  a.points_world.clear();  // the cache alone must answer
  a.points_camera.clear();
  const StaticConstraint st{StaticConstraint::Options{}};
  EXPECT_DOUBLE_EQ(st.Overlap(a, b), 0.5);
  // A cache of another voxel size is not used: a has no points left, so s = 0.
  StaticConstraint::Options o;
  o.voxel_size = 0.04f;
  EXPECT_DOUBLE_EQ(StaticConstraint(o).Overlap(a, b), 0.0);
  EXPECT_EQ(b.features.occupancy.voxel_size, 0.02f);  // unchanged by the slow path
}

TEST(StaticConstraint, ToleranceCountsCellsNextToTheOtherSet) {
  const Candidate a = CellBox(0, 10, 10, 2);          // x cells 0..9, 200 cells
  const Candidate beside = CellBox(10, 5, 10, 2);     // x cells 10..14, 100 cells, touching a
  const Candidate same_size = CellBox(10, 10, 10, 2); // x cells 10..19, 200 cells
  StaticConstraint::Options o;
  EXPECT_DOUBLE_EQ(StaticConstraint(o).Overlap(a, beside), 0.0);
  o.tolerance_voxels = 1;  // column x = 10 lies next to a: 20 of beside's 100 cells
  EXPECT_DOUBLE_EQ(StaticConstraint(o).Overlap(a, beside), 0.2);
  EXPECT_DOUBLE_EQ(StaticConstraint(o).Overlap(beside, a), 0.2);
  EXPECT_DOUBLE_EQ(StaticConstraint(o).Overlap(a, same_size), 0.1);  // 20 of 200 either way
  EXPECT_DOUBLE_EQ(StaticConstraint(o).Overlap(a, a), 1.0);
  o.tolerance_voxels = 2;  // columns 10 and 11
  EXPECT_DOUBLE_EQ(StaticConstraint(o).Overlap(a, beside), 0.4);
  // A copy shifted by one cell along z (drift between visits) still overlaps completely.
  std::vector<Eigen::Vector3f> shifted = a.points_world;
  for (auto& p : shifted) p.z() += 0.02f;
  o.tolerance_voxels = 1;
  EXPECT_DOUBLE_EQ(StaticConstraint(o).Overlap(a, CandidateFrom(shifted)), 1.0);
  EXPECT_DOUBLE_EQ(StaticConstraint(StaticConstraint::Options{}).Overlap(a, CandidateFrom(shifted)), 0.5);
}

TEST(StaticOptions, ValidationJsonAndRegistry) {
  StaticConstraint::Options o;
  o.voxel_size = 0.0f;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("voxel_size"));
  o = StaticConstraint::Options{};
  o.min_overlap = 1.0f;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("min_overlap"));
  o = StaticConstraint::Options{};
  o.tolerance_voxels = 4;
  EXPECT_EQ(std::string(o.Validate().message()), "tolerance_voxels must lie in [0, 3], got 4");
  o = StaticConstraint::Options{};
  o.voxel_size = 0.05f;
  o.tolerance_voxels = 2;
  const nlohmann::json j = o;
  EXPECT_EQ(nlohmann::json(j.get<StaticConstraint::Options>()), j);

  const ConstraintInfo* info = ConstraintRegistry::Builtin().Find("static");
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->kind, ConstraintKind::kEdge);
  EXPECT_EQ(info->cost, 10.0);
  const auto bad = info->factory({{"voxel_size", 2.0}});
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("options of constraint 'static': voxel_size"));
}

}  // namespace
}  // namespace lrod::discovery
