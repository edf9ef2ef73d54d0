#include "discovery/outlier_filter.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "discovery/testing/pcl_outlier_reference.h"

namespace lrod::discovery {
namespace {

using testing::PclStatisticalInliers;

// A noisy sheet on a 3 mm lattice, bent and tilted, far from the origin (as an object model in
// a room), with stray points around it, some points repeated, and the order shuffled.
std::vector<Eigen::Vector3f> ModelLikeCloud(unsigned seed, Eigen::Vector3f offset) {
  std::mt19937 random(seed);
  std::normal_distribution<float> noise(0.0f, 0.0008f);
  std::uniform_real_distribution<float> stray(-0.06f, 0.16f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 30; ++j) {
      const float x = 0.003f * i, y = 0.003f * j;
      points.push_back(offset + Eigen::Vector3f(x + noise(random), y + noise(random),
                                                0.2f * x * x + 0.1f * y + noise(random)));
    }
  }
  for (int i = 0; i < 25; ++i) points.push_back(offset + Eigen::Vector3f(stray(random), stray(random), stray(random)));
  for (int i = 0; i < 10; ++i) points.push_back(points[static_cast<size_t>(i * 37)]);
  std::shuffle(points.begin(), points.end(), random);
  return points;
}

TEST(StatisticalInliers, KeepsWhatPclsFilterKeepsOnModelLikeClouds) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const auto points = ModelLikeCloud(seed, Eigen::Vector3f(3.7f, -12.2f, 0.85f));
    for (const int k : {1, 5, 12}) {
      for (const double mul : {1.0, 2.0}) {
        const auto want = PclStatisticalInliers(points, k, mul);
        ASSERT_LT(want.size(), points.size()) << "the strays should go, seed " << seed;
        EXPECT_EQ(StatisticalInliers(points, k, mul, 0.0045f), want)
            << "seed " << seed << " k " << k << " stddev " << mul;
        // The cell size changes the speed only.
        EXPECT_EQ(StatisticalInliers(points, k, mul, 0.0021f), want) << "seed " << seed;
        EXPECT_EQ(StatisticalInliers(points, k, mul, 0.009f), want) << "seed " << seed;
        EXPECT_EQ(StatisticalInliers(points, k, mul, 0.5f), want) << "seed " << seed;
      }
    }
  }
}

TEST(StatisticalInliers, KeepsWhatPclsFilterKeepsOnScatteredAndLongClouds) {
  std::mt19937 random(7);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<Eigen::Vector3f> scattered, long_thin;
  for (int i = 0; i < 3000; ++i) {
    scattered.emplace_back(unit(random) * 0.3f, unit(random) * 0.3f, unit(random) * 0.3f);
    // 40 m long and 1 mm cells: the grid must grow its cells to fit.
    long_thin.emplace_back(unit(random) * 40.0f, unit(random) * 0.01f, unit(random) * 0.01f);
  }
  EXPECT_EQ(StatisticalInliers(scattered, 12, 2.0, 0.02f), PclStatisticalInliers(scattered, 12, 2.0));
  EXPECT_EQ(StatisticalInliers(long_thin, 12, 2.0, 0.001f), PclStatisticalInliers(long_thin, 12, 2.0));
}

TEST(StatisticalInliers, DropsTheStrayPointOfALine) {
  // Points 1 cm apart on a line, and one 1 m off it. With one neighbour, every line point's
  // mean distance is 0.01 and the stray's is 1 m minus a little: the threshold at one standard
  // deviation lies between them.
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 20; ++i) points.emplace_back(0.01f * i, 0.0f, 0.0f);
  points.emplace_back(0.1f, 1.0f, 0.0f);
  std::vector<uint32_t> line(20);
  for (uint32_t i = 0; i < 20; ++i) line[i] = i;
  EXPECT_EQ(StatisticalInliers(points, 1, 1.0, 0.03f), line);
}

TEST(StatisticalInliers, KeepsEveryPointOfASmallCloud) {
  const std::vector<Eigen::Vector3f> points = {{0, 0, 0}, {1, 0, 0}, {0, 5, 0}};
  EXPECT_EQ(StatisticalInliers(points, 3, 1.0, 0.01f), (std::vector<uint32_t>{0, 1, 2}));
  EXPECT_EQ(StatisticalInliers(points, 0, 1.0, 0.01f), (std::vector<uint32_t>{0, 1, 2}));
}

}  // namespace
}  // namespace lrod::discovery
