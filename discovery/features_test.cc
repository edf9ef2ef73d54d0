#include "discovery/features.h"

#include <numeric>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pcl/features/fpfh.h>
#include <pcl/features/normal_3d.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include "discovery/constraints/test_shapes.h"

namespace lrod::discovery {
namespace {

using ::testing::HasSubstr;
using testing::CandidateFrom;
using testing::GridCube;
using testing::GridPlane;
using testing::SpherePoints;

constexpr std::array<uint8_t, 3> kBlack = {0, 0, 0};
constexpr std::array<uint8_t, 3> kWhite = {255, 255, 255};

double Sum(const std::vector<float>& v) { return std::accumulate(v.begin(), v.end(), 0.0); }

TEST(LabHistogram, BlackAndWhiteFallInTheirBins) {
  // OpenCV 8-bit LAB: black = (0, 128, 128), white = (255, 128, 128); bin = v * bins / 256.
  const std::vector<std::array<uint8_t, 3>> colors = {kBlack, kWhite, kWhite, kWhite};
  const std::vector<float> h6 = LabHistogram(colors, 6);
  ASSERT_EQ(h6.size(), 216u);
  EXPECT_FLOAT_EQ(h6[(0 * 6 + 3) * 6 + 3], 0.25f);
  EXPECT_FLOAT_EQ(h6[(5 * 6 + 3) * 6 + 3], 0.75f);
  EXPECT_NEAR(Sum(h6), 1.0, 1e-6);

  const std::vector<float> h10 = LabHistogram(colors, 10);
  ASSERT_EQ(h10.size(), 1000u);
  EXPECT_FLOAT_EQ(h10[(0 * 10 + 5) * 10 + 5], 0.25f);
  EXPECT_FLOAT_EQ(h10[(9 * 10 + 5) * 10 + 5], 0.75f);
}

TEST(LabHistogram, SaturatedRedHasHighAAndLowIsEmpty) {
  // Pure red: L* 53, a* +80, b* +67 -> 8-bit (136, 208, 195) -> 6-bin (3, 4, 4).
  const std::vector<std::array<uint8_t, 3>> red = {{255, 0, 0}};
  const std::vector<float> h = LabHistogram(red, 6);
  EXPECT_FLOAT_EQ(h[(3 * 6 + 4) * 6 + 4], 1.0f);
  const std::vector<float> empty = LabHistogram({}, 6);
  ASSERT_EQ(empty.size(), 216u);
  EXPECT_EQ(Sum(empty), 0.0);
}

TEST(ChiSquaredDistance, HandComputedCases) {
  const std::vector<float> a = {1.0f, 0.0f}, b = {0.5f, 0.5f}, c = {0.0f, 1.0f};
  EXPECT_DOUBLE_EQ(ChiSquaredDistance(a, a), 0.0);
  EXPECT_DOUBLE_EQ(ChiSquaredDistance(a, c), 1.0);
  // 0.5 * (0.25 / 1.5 + 0.25 / 0.5) = 1/3.
  EXPECT_NEAR(ChiSquaredDistance(a, b), 1.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(ChiSquaredDistance(a, b), ChiSquaredDistance(b, a));
  EXPECT_DOUBLE_EQ(ChiSquaredDistance(a, std::vector<float>{1.0f}), 1.0);  // size mismatch
}

TEST(ComputeGeometry, LineIsLinear) {
  CandidateFeatures f;
  ComputeGeometry(GridPlane({0, 0, 0}, {0.01f, 0, 0}, {0, 0, 0}, 31, 1), f);
  EXPECT_TRUE(f.geometry_computed);
  EXPECT_EQ(f.num_points, 31u);
  EXPECT_NEAR(f.shape.linearity, 1.0f, 1e-5);
  EXPECT_NEAR(f.shape.planarity, 0.0f, 1e-5);
  EXPECT_NEAR(f.shape.scatterness, 0.0f, 1e-5);
  EXPECT_NEAR(f.extent[0], 0.30f, 1e-5);
  EXPECT_NEAR(f.extent[1], 0.0f, 1e-5);
  EXPECT_TRUE(f.centroid_world.isApprox(Eigen::Vector3f(0.15f, 0, 0), 1e-5f));
}

TEST(ComputeGeometry, SquareIsPlanar) {
  CandidateFeatures f;
  ComputeGeometry(GridPlane({1, 2, 3}, {0.01f, 0, 0}, {0, 0.01f, 0}, 21, 21), f);
  EXPECT_NEAR(f.shape.linearity, 0.0f, 1e-4);
  EXPECT_NEAR(f.shape.planarity, 1.0f, 1e-4);
  EXPECT_NEAR(f.shape.scatterness, 0.0f, 1e-5);
  EXPECT_NEAR(f.extent[0], 0.20f, 1e-5);
  EXPECT_NEAR(f.extent[1], 0.20f, 1e-5);
  EXPECT_NEAR(f.extent[2], 0.0f, 1e-5);
  EXPECT_NEAR(f.eigenvalues[2], 0.0f, 1e-9);
}

TEST(ComputeGeometry, CubeIsScattered) {
  CandidateFeatures f;
  ComputeGeometry(GridCube({0, 0, 0}, 0.01f, 5), f);
  EXPECT_NEAR(f.shape.scatterness, 1.0f, 1e-4);
  EXPECT_NEAR(f.shape.linearity + f.shape.planarity, 0.0f, 1e-4);
  EXPECT_NEAR(f.extent[0], 0.04f, 1e-5);
  EXPECT_NEAR(f.extent[2], 0.04f, 1e-5);
  // Variance of 0, 1, .., 4 cm: 2 cm^2.
  EXPECT_NEAR(f.eigenvalues[0], 2e-4f, 1e-8);
}

TEST(ComputeGeometry, RectangleLinearityIsOneMinusSquaredAspect) {
  // Same grid, spacings 2:1: variances 4:1, so linearity 1 - 1/4 and planarity 1/4.
  CandidateFeatures f;
  ComputeGeometry(GridPlane({0, 0, 0}, {0.02f, 0, 0}, {0, 0.01f, 0}, 11, 11), f);
  EXPECT_NEAR(f.shape.linearity, 0.75f, 1e-5);
  EXPECT_NEAR(f.shape.planarity, 0.25f, 1e-5);
  EXPECT_NEAR(f.shape.linearity + f.shape.planarity + f.shape.scatterness, 1.0f, 1e-6);
}

TEST(ComputeGeometry, EmptyAndSinglePointAreZero) {
  CandidateFeatures f;
  ComputeGeometry({}, f);
  EXPECT_TRUE(f.geometry_computed);
  EXPECT_EQ(f.num_points, 0u);
  const std::vector<Eigen::Vector3f> one = {{1, 2, 3}};
  ComputeGeometry(one, f);
  EXPECT_EQ(f.num_points, 1u);
  EXPECT_EQ(f.shape.linearity, 0.0f);
  EXPECT_EQ(f.extent[0], 0.0f);
  EXPECT_TRUE(f.centroid_world.isApprox(Eigen::Vector3f(1, 2, 3)));
}

TEST(ComputeGeometry, BoxSeenAcrossACornerMeasuresItsSidesNotItsDiagonal) {
  // Front (0.50 x 0.30 m) and side (0.38 x 0.30 m) of a box, an L in plan, turned 20 degrees
  // about the vertical: the points spread most along the footprint's diagonal, and the extent
  // along the principal axes was 0.60 m. The sides are what a size constraint compares.
  std::vector<Eigen::Vector3f> points = GridPlane({0, 0, 0}, {0.01f, 0, 0}, {0, 0, 0.01f}, 51, 31);
  const std::vector<Eigen::Vector3f> side =
      GridPlane({0.5f, 0.01f, 0}, {0, 0.01f, 0}, {0, 0, 0.01f}, 38, 31);
  points.insert(points.end(), side.begin(), side.end());
  const Eigen::Matrix3f yaw = Eigen::AngleAxisf(20.0f * 3.14159265f / 180.0f, Eigen::Vector3f::UnitZ()).matrix();
  for (auto& p : points) p = yaw * p + Eigen::Vector3f(1.0f, 2.0f, 0.7f);
  CandidateFeatures f;
  ComputeGeometry(points, f);
  EXPECT_NEAR(f.extent[0], 0.50f, 0.005f);
  EXPECT_NEAR(f.extent[1], 0.38f, 0.005f);
  EXPECT_NEAR(f.extent[2], 0.30f, 0.005f);

  // No search: the principal axes, and the diagonal (0.62 m here) as the longest side.
  CandidateFeatures along_pca;
  ComputeGeometry(points, along_pca, /*box_search_points=*/0);
  EXPECT_GT(along_pca.extent[0], 0.6f);
  // A sample of 64 of the 2759 points finds the same sides.
  CandidateFeatures sampled;
  ComputeGeometry(points, sampled, /*box_search_points=*/64);
  EXPECT_NEAR(sampled.extent[0], 0.50f, 0.005f);
  EXPECT_NEAR(sampled.extent[1], 0.38f, 0.005f);
}

TEST(ComputeOccupancy, CountsCellsAndFloorsNegatives) {
  // 0.001 and 0.019 share cell 0; -0.001 is in cell -1; 0.021 in cell 1 (2 cm cells).
  const std::vector<Eigen::Vector3f> a = {{0.001f, 0, 0}, {0.019f, 0, 0}, {-0.001f, 0, 0}};
  const std::vector<Eigen::Vector3f> b = {{0.010f, 0, 0}, {0.021f, 0, 0}};
  const VoxelOccupancy va = ComputeOccupancy(a, 0.02f), vb = ComputeOccupancy(b, 0.02f);
  EXPECT_EQ(va.voxel_size, 0.02f);
  EXPECT_EQ(va.keys.size(), 2u);
  EXPECT_EQ(vb.keys.size(), 2u);
  EXPECT_TRUE(std::is_sorted(va.keys.begin(), va.keys.end()));
  EXPECT_EQ(CountCommonKeys(va.keys, vb.keys), 1u);
  EXPECT_EQ(CountCommonKeys(va.keys, va.keys), 2u);
}

TEST(VoxelCentroids, AveragesThePointsOfEachCell) {
  const std::vector<Eigen::Vector3f> points = {
      {0.002f, 0.002f, 0.002f}, {0.008f, 0.004f, 0.002f}, {0.015f, 0.005f, 0.005f}};
  const auto centroids = VoxelCentroids(points, 0.01f);
  ASSERT_EQ(centroids.size(), 2u);
  EXPECT_TRUE(centroids[0].isApprox(Eigen::Vector3f(0.005f, 0.003f, 0.002f), 1e-5f));
  EXPECT_TRUE(centroids[1].isApprox(points[2], 1e-6f));
}

TEST(VoxelColorGrid, AveragesPointsAndColoursPerCellInKeyOrder) {
  // Coordinates and colours chosen so that the sums are exact: one cell at x in [0.25, 0.5)
  // (voxel 0.25) holding two points, one at x in [0, 0.25), a NaN that is skipped.
  const std::vector<Eigen::Vector3f> points = {{0.3125f, 0.0625f, 0.0625f},
                                               {0.0625f, 0.0625f, 0.0625f},
                                               {0.4375f, 0.125f, 0.0625f},
                                               {NAN, 0.0f, 0.0f}};
  const std::vector<std::array<uint8_t, 3>> colors = {{10, 20, 30}, {1, 2, 3}, {11, 21, 32}, {0, 0, 0}};
  VoxelColorGrid grid(0.25f);
  grid.Add(points, colors);
  EXPECT_EQ(grid.cells(), 2u);
  std::vector<Eigen::Vector3f> centres;
  std::vector<std::array<uint8_t, 3>> means;
  grid.Extract(centres, means);
  ASSERT_EQ(centres.size(), 2u);
  ASSERT_EQ(means.size(), 2u);
  EXPECT_EQ(centres[0], Eigen::Vector3f(0.0625f, 0.0625f, 0.0625f));  // the lower x cell first
  EXPECT_EQ(centres[1], Eigen::Vector3f(0.375f, 0.09375f, 0.0625f));
  EXPECT_EQ(means[0], (std::array<uint8_t, 3>{1, 2, 3}));
  EXPECT_EQ(means[1], (std::array<uint8_t, 3>{11, 21, 31}));  // 10.5 and 20.5 round up
}

TEST(VoxelColorGrid, BatchesAndTransformsGiveWhatOneBatchGives) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> grid_step(0, 255);  // multiples of 1/256 m: exact sums
  std::vector<Eigen::Vector3f> points;
  std::vector<std::array<uint8_t, 3>> colors;
  for (int i = 0; i < 3000; ++i) {
    points.emplace_back(grid_step(rng) / 256.0f, grid_step(rng) / 256.0f, grid_step(rng) / 256.0f);
    colors.push_back({static_cast<uint8_t>(grid_step(rng)), static_cast<uint8_t>(i % 256), 7});
  }
  VoxelColorGrid whole(0.1f);
  whole.Add(points, colors);
  // The same points in three batches, the last one given shifted back by 1 m and moved by the
  // transform; the second without colours (grey).
  VoxelColorGrid batched(0.1f);
  const std::span<const Eigen::Vector3f> all(points);
  batched.Add(all.subspan(0, 1000), std::span(colors).subspan(0, 1000));
  std::vector<Eigen::Vector3f> shifted;
  for (size_t i = 2000; i < points.size(); ++i) shifted.push_back(points[i] - Eigen::Vector3f(1, 0, 0));
  Eigen::Isometry3f back = Eigen::Isometry3f::Identity();
  back.translation() = Eigen::Vector3f(1, 0, 0);
  batched.Add(shifted, std::span(colors).subspan(2000), back);
  batched.Add(all.subspan(1000, 1000), {});

  std::vector<std::array<uint8_t, 3>> grey_middle = colors;
  for (size_t i = 1000; i < 2000; ++i) grey_middle[i] = {128, 128, 128};
  VoxelColorGrid expected(0.1f);
  expected.Add(points, grey_middle);
  std::vector<Eigen::Vector3f> got_points, expected_points, whole_points;
  std::vector<std::array<uint8_t, 3>> got_colors, expected_colors, whole_colors;
  batched.Extract(got_points, got_colors);
  expected.Extract(expected_points, expected_colors);
  whole.Extract(whole_points, whole_colors);
  EXPECT_EQ(got_points, expected_points);
  EXPECT_EQ(got_colors, expected_colors);
  EXPECT_EQ(got_points, whole_points);  // the colours differ, the cells do not
  EXPECT_LE(whole.cells(), 1000u);  // 10 x 10 x 10 cells at most, whatever the 3000 points
}

TEST(ComputeFpfh, CappedSetEqualsTheChosenEntriesOfTheFullSet) {
  // A noisy sphere and a plane beside it at 3 mm: thousands of descriptors, some centres
  // without a normal or a partner. The capped computation works out only the chosen
  // descriptors and their neighbours' SPFH; it must give the very floats of the full set's
  // entries k * n / max.
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.0008f);
  std::vector<Eigen::Vector3f> points = SpherePoints({0.1f, 0.0f, 1.0f}, 0.06f, 6000);
  for (auto& p : points) p += Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
  for (const auto& p : GridPlane({-0.2f, -0.1f, 1.1f}, {0.002f, 0, 0}, {0, 0.002f, 0}, 80, 60)) {
    points.push_back(p);
  }
  points.push_back({0.5f, 0.5f, 0.5f});  // a lone point: no normal
  // A centre with a normal (two neighbours within the 6 mm normal radius) whose neighbours have
  // none (they are 10 mm apart): no partner, so no descriptor, and it must not count among
  // those the chosen entries are taken from.
  for (float x : {-0.005f, 0.0f, 0.005f}) points.push_back({0.3f + x, 0.3001f, 0.3001f});
  FpfhOptions all = FpfhOptions::ForVoxelSize(0.003f);
  const FpfhSet full = ComputeFpfh(points, Eigen::Vector3f::Zero(), all);
  ASSERT_GT(full.descriptors.size(), 1000u);
  for (int max : {1, 7, 128, 999}) {
    FpfhOptions capped = all;
    capped.max_descriptors = max;
    const FpfhSet got = ComputeFpfh(points, Eigen::Vector3f::Zero(), capped);
    ASSERT_EQ(got.descriptors.size(), static_cast<size_t>(max));
    ASSERT_EQ(got.centres.size(), static_cast<size_t>(max));
    for (size_t k = 0; k < got.descriptors.size(); ++k) {
      const size_t i = k * full.descriptors.size() / static_cast<size_t>(max);
      EXPECT_EQ(got.centres[k], full.centres[i]) << "max " << max << ", entry " << k;
      EXPECT_EQ(got.descriptors[k], full.descriptors[i]) << "max " << max << ", entry " << k;
    }
  }
  // A cap above the count keeps everything.
  FpfhOptions large = all;
  large.max_descriptors = static_cast<int>(full.descriptors.size()) + 5;
  EXPECT_EQ(ComputeFpfh(points, Eigen::Vector3f::Zero(), large).descriptors, full.descriptors);
}

TEST(ComputeFpfh, DescriptorsAreNormalisedOneVoxelEach) {
  // 20 x 20 cm plane sampled every 2.5 mm, offset so that no sample sits on a cell boundary.
  const auto plane = GridPlane({0.00125f, 0.00125f, 0.5f}, {0.0025f, 0, 0}, {0, 0.0025f, 0}, 80, 80);
  const FpfhSet set = ComputeFpfh(plane, Eigen::Vector3f::Zero(), FpfhOptions::ForVoxelSize(0.01f));
  EXPECT_EQ(set.voxel_size, 0.01f);
  EXPECT_EQ(set.descriptors.size(), 400u);
  ASSERT_EQ(set.centres.size(), set.descriptors.size());
  for (const auto& d : set.descriptors) {
    EXPECT_NEAR(std::accumulate(d.begin(), d.end(), 0.0), 1.0, 1e-5);
  }
}

// PCL's pipeline (NormalEstimation, FPFHEstimation) on the same voxel centroids with the same
// radii and viewpoint, each descriptor divided by its sum (300).
std::vector<std::array<float, 33>> PclFpfh(const std::vector<Eigen::Vector3f>& centres,
                                           const FpfhOptions& o, const Eigen::Vector3f& viewpoint) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : centres) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(cloud);
  ne.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>));
  ne.setRadiusSearch(o.normal_radius);
  ne.setViewPoint(viewpoint.x(), viewpoint.y(), viewpoint.z());
  ne.compute(*normals);
  pcl::PointCloud<pcl::FPFHSignature33> out;
  pcl::FPFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> fpfh;
  fpfh.setInputCloud(cloud);
  fpfh.setInputNormals(normals);
  fpfh.setSearchMethod(pcl::search::KdTree<pcl::PointXYZ>::Ptr(new pcl::search::KdTree<pcl::PointXYZ>));
  fpfh.setRadiusSearch(o.feature_radius);
  fpfh.compute(out);
  std::vector<std::array<float, 33>> result;
  for (const auto& d : out) {
    std::array<float, 33> h;
    const double sum = std::accumulate(d.histogram, d.histogram + 33, 0.0);
    for (int b = 0; b < 33; ++b) h[b] = static_cast<float>(d.histogram[b] / sum);
    result.push_back(h);
  }
  return result;
}

TEST(ComputeFpfh, MatchesPclOnTheSameCloud) {
  // A noisy sphere and a noisy box corner, so that normals and pair angles vary.
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.002f);
  std::uniform_real_distribution<float> side(0.0f, 0.12f);
  std::vector<Eigen::Vector3f> points = SpherePoints({0.0f, 0.0f, 1.0f}, 0.06f, 3000);
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector3f p = i % 3 == 0 ? Eigen::Vector3f(side(rng), side(rng), 0.0f)
                        : i % 3 == 1 ? Eigen::Vector3f(side(rng), 0.0f, side(rng))
                                     : Eigen::Vector3f(0.0f, side(rng), side(rng));
    points.push_back(p + Eigen::Vector3f(0.3f, -0.1f, 1.0f));
  }
  for (auto& p : points) p += Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
  const Eigen::Vector3f viewpoint(0.1f, 0.2f, 0.0f);
  for (const FpfhOptions& o : {FpfhOptions::ForVoxelSize(0.01f), FpfhOptions{0.01f, 0.02f, 0.05f}}) {
    const FpfhSet ours = ComputeFpfh(points, viewpoint, o);
    const std::vector<Eigen::Vector3f> centres = VoxelCentroids(points, o.voxel_size);
    const auto theirs = PclFpfh(centres, o, viewpoint);
    ASSERT_EQ(ours.descriptors.size(), centres.size());  // every voxel has a normal here
    ASSERT_EQ(theirs.size(), centres.size());
    double total_l1 = 0.0, worst_l1 = 0.0;
    for (size_t i = 0; i < centres.size(); ++i) {
      EXPECT_EQ(ours.centres[i], centres[i]);
      double l1 = 0.0;
      for (int b = 0; b < 33; ++b) l1 += std::abs(ours.descriptors[i][b] - theirs[i][b]);
      total_l1 += l1;
      worst_l1 = std::max(worst_l1, l1);
    }
    // Only float rounding differs (PCL's float covariances, summation order), which can move a
    // pair across a bin edge now and then: a pair in an SPFH of k pairs is worth 2/(3k) of L1.
    EXPECT_LT(total_l1 / centres.size(), 1e-3) << "feature_radius " << o.feature_radius;
    EXPECT_LT(worst_l1, 0.05) << "feature_radius " << o.feature_radius;
  }
}

TEST(ComputeFpfh, TooFewPointsGiveNoDescriptors) {
  const std::vector<Eigen::Vector3f> two = {{0, 0, 0}, {0.1f, 0, 0}};
  const FpfhSet set = ComputeFpfh(two, Eigen::Vector3f::Zero(), FpfhOptions::ForVoxelSize(0.01f));
  EXPECT_TRUE(set.empty());
  EXPECT_EQ(set.voxel_size, 0.01f);  // computed, and empty
}

TEST(ComputeFeatures, LocalOptionsFillTheLocalDescriptorsOnly) {
  Candidate c = CandidateFrom(SpherePoints({0, 0, 1}, 0.05f, 3000), kWhite);
  ComputeFeatures(c, FeatureOptions::Local());
  EXPECT_EQ(c.features.lab_histogram_6.size(), 216u);
  EXPECT_TRUE(c.features.lab_histogram_10.empty());
  EXPECT_EQ(c.features.fpfh_1cm.voxel_size, 0.01f);
  EXPECT_FALSE(c.features.fpfh_1cm.empty());
  EXPECT_EQ(c.features.fpfh_3mm.voxel_size, 0.0f);
  EXPECT_TRUE(c.features.geometry_computed);
  EXPECT_NEAR(c.features.extent[0], 0.10f, 2e-3);
  EXPECT_EQ(c.features.occupancy.voxel_size, 0.02f);
  EXPECT_FALSE(c.features.occupancy.keys.empty());

  ComputeFeatures(c, FeatureOptions::Global());
  EXPECT_EQ(c.features.lab_histogram_10.size(), 1000u);
  EXPECT_EQ(c.features.fpfh_3mm.voxel_size, 0.003f);
  EXPECT_GT(c.features.fpfh_3mm.descriptors.size(), c.features.fpfh_1cm.descriptors.size());
}

TEST(ComputeFeatures, GlobalOptionsCacheTheBlockingSummaries) {
  std::vector<Eigen::Vector3f> points = GridCube({0.08f, -0.22f, 0.98f}, 0.005f, 9);
  points.push_back(Eigen::Vector3f(std::nanf(""), 0, 0));  // ignored, as by the geometry
  Candidate c = CandidateFrom(points, std::array<uint8_t, 3>{200, 30, 30});
  FeatureOptions options = FeatureOptions::Global();
  options.trimmed_box_fraction = 0.2f;  // more than one 81-point layer of the cube at each end
  ComputeFeatures(c, options);
  EXPECT_TRUE(c.features.geometry_computed);
  // The cube spans origin .. origin + 8 steps.
  EXPECT_NEAR(c.features.bounds_lo.x(), 0.08f, 1e-5);
  EXPECT_NEAR(c.features.bounds_hi.z(), 1.02f, 1e-5);
  ASSERT_TRUE(c.features.mean_lab_computed);
  EXPECT_EQ(c.features.mean_lab, MeanLab(c.colors));
  EXPECT_GT(c.features.mean_lab[1], 128.0f + 40.0f);  // red: a far above neutral
  EXPECT_EQ(c.features.trimmed_box_fraction, 0.2f);
  ASSERT_TRUE(c.features.trimmed_box_valid);
  Eigen::Vector3f lo, hi;
  ASSERT_TRUE(TrimmedBounds(points, 0.2f, &lo, &hi));
  EXPECT_EQ(c.features.trimmed_lo, lo);
  EXPECT_EQ(c.features.trimmed_hi, hi);
  EXPECT_GT(lo.x(), c.features.bounds_lo.x());  // a fifth of the points cut at each end
  EXPECT_LT(hi.y(), c.features.bounds_hi.y());
}

TEST(TrimmedBounds, QuantilesPerAxisAndTooFewPoints) {
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 10; ++i) points.emplace_back(i, -i, 2 * i);
  Eigen::Vector3f lo, hi;
  ASSERT_TRUE(TrimmedBounds(points, 0.2f, &lo, &hi));  // cut = floor(0.2 * 10) = 2
  EXPECT_EQ(lo, Eigen::Vector3f(2, -7, 4));
  EXPECT_EQ(hi, Eigen::Vector3f(7, -2, 14));
  points.resize(2);
  EXPECT_FALSE(TrimmedBounds(points, 0.0f, &lo, &hi));
  EXPECT_TRUE(MeanLab({}).isZero());
}

TEST(ComputeFeatures, MissingOnlyKeepsWhatIsThere) {
  Candidate c = CandidateFrom(SpherePoints({0, 0, 1}, 0.05f, 2000), kBlack);
  std::vector<float> sentinel(216, 0.0f);
  sentinel[7] = 1.0f;
  c.features.lab_histogram_6 = sentinel;
  ComputeMissingFeatures(c, FeatureOptions::Local());
  EXPECT_EQ(c.features.lab_histogram_6, sentinel);
  EXPECT_TRUE(c.features.geometry_computed);
  EXPECT_FALSE(c.features.fpfh_1cm.empty());

  ComputeFeatures(c, FeatureOptions::Local());
  EXPECT_NE(c.features.lab_histogram_6, sentinel);
  EXPECT_FLOAT_EQ(c.features.lab_histogram_6[(0 * 6 + 3) * 6 + 3], 1.0f);
}

TEST(ComputeFeatures, IsDeterministic) {
  Candidate a = CandidateFrom(SpherePoints({0.3f, -0.2f, 1.1f}, 0.06f, 2500), kWhite);
  Candidate b = a;
  ComputeFeatures(a, FeatureOptions::Local());
  ComputeFeatures(b, FeatureOptions::Local());
  EXPECT_EQ(a.features.fpfh_1cm.descriptors, b.features.fpfh_1cm.descriptors);
  EXPECT_EQ(a.features.occupancy.keys, b.features.occupancy.keys);
  EXPECT_EQ(a.features.extent, b.features.extent);
}

TEST(WorldPoints, FallsBackToPoseTimesCameraPoints) {
  Candidate c;
  c.points_camera = {{0, 0, 1}};
  c.pose = Eigen::Translation3d(1, 2, 3) * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY());
  std::vector<Eigen::Vector3f> scratch;
  const auto& world = WorldPoints(c, scratch);
  ASSERT_EQ(world.size(), 1u);
  EXPECT_TRUE(world[0].isApprox(Eigen::Vector3f(2, 2, 3), 1e-6f));  // z axis turns into +x

  Candidate d;
  d.points_world = world;
  d.pose = c.pose;
  const auto& camera = CameraPoints(d, scratch);
  EXPECT_TRUE(camera[0].isApprox(Eigen::Vector3f(0, 0, 1), 1e-6f));
}

TEST(FeatureOptions, ValidateNamesTheField) {
  FeatureOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.local_fpfh.feature_radius = 0.01f;  // below normal_radius 0.02
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("local_fpfh.feature_radius"));
  o = FeatureOptions{};
  o.global_fpfh.voxel_size = -1.0f;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("global_fpfh.voxel_size"));
  o = FeatureOptions{};
  o.occupancy_voxel_size = -0.5f;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("occupancy_voxel_size"));
  o = FeatureOptions{};
  o.box_search_points = -1;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("box_search_points"));
}

TEST(FeatureOptions, JsonRoundTripAndPartialOverride) {
  FeatureOptions o = FeatureOptions::Global();
  o.global_fpfh.feature_radius = 0.02f;
  const nlohmann::json j = o;
  const FeatureOptions back = j.get<FeatureOptions>();
  EXPECT_EQ(nlohmann::json(back), j);
  EXPECT_FALSE(back.lab_histogram_6);
  EXPECT_FLOAT_EQ(back.global_fpfh.feature_radius, 0.02f);
  EXPECT_EQ(back.box_search_points, 2048);

  const FeatureOptions partial =
      nlohmann::json{{"local_fpfh", {{"feature_radius", 0.04}}}}.get<FeatureOptions>();
  EXPECT_FLOAT_EQ(partial.local_fpfh.feature_radius, 0.04f);
  EXPECT_FLOAT_EQ(partial.local_fpfh.normal_radius, 0.02f);  // default kept
  EXPECT_TRUE(partial.lab_histogram_6);
}

// The radix path and the fallbacks give std::sort's order: keys spanning few cells (radix, with
// duplicate keys whose indices must stay ascending), a wide span (std::sort), tiny inputs.
TEST(SortByKeyThenIndex, EqualsStdSort) {
  std::mt19937 rng(7);
  auto key = [](uint64_t x, uint64_t y, uint64_t z) { return (x << 42) | (y << 21) | z; };
  for (const uint64_t span : {uint64_t{1}, uint64_t{3}, uint64_t{40}, uint64_t{700}, uint64_t{1} << 20}) {
    for (const size_t n : {size_t{0}, size_t{5}, size_t{63}, size_t{64}, size_t{3000}}) {
      std::uniform_int_distribution<uint64_t> coordinate(0, span - 1);
      const uint64_t base = (uint64_t{1} << 20) - span / 2;  // around the offset origin
      std::vector<std::pair<uint64_t, uint32_t>> cells;
      for (size_t i = 0; i < n; ++i) {
        cells.emplace_back(key(base + coordinate(rng), base + coordinate(rng), base + coordinate(rng)),
                           static_cast<uint32_t>(2 * i));  // ascending, not contiguous
      }
      auto expected = cells;
      std::sort(expected.begin(), expected.end());
      internal::SortByKeyThenIndex(cells);
      EXPECT_EQ(cells, expected) << "span " << span << ", n " << n;
    }
  }
}

}  // namespace
}  // namespace lrod::discovery
