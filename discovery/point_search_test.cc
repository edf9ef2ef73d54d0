#include "discovery/point_search.h"

#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <pcl/point_cloud.h>

namespace lrod::discovery {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// A random cloud in a 20 cm box with a few NaN points, which both trees must leave out.
Cloud::Ptr RandomCloud(int n, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<float> coordinate(-0.1f, 0.1f);
  auto cloud = std::make_shared<Cloud>();
  for (int i = 0; i < n; ++i) {
    if (i % 97 == 5) {
      const float nan = std::numeric_limits<float>::quiet_NaN();
      cloud->push_back(pcl::PointXYZ(nan, 0.0f, nan));
    } else {
      cloud->push_back(pcl::PointXYZ(coordinate(random), coordinate(random), coordinate(random)));
    }
  }
  return cloud;
}

TEST(DirectKdTree, NearestNeighboursAreThoseOfPclsKdTree) {
  const Cloud::Ptr cloud = RandomCloud(2000, 1);
  const Cloud::Ptr queries = RandomCloud(300, 2);
  pcl::search::KdTree<pcl::PointXYZ> reference;
  reference.setInputCloud(cloud);
  DirectKdTree direct;
  direct.setInputCloud(cloud);
  for (const int k : {1, 5, 13}) {
    for (const auto& q : *queries) {
      if (!std::isfinite(q.x)) continue;
      pcl::Indices want, got;
      std::vector<float> want_d, got_d;
      const int want_n = reference.nearestKSearch(q, k, want, want_d);
      const int got_n = direct.nearestKSearch(q, k, got, got_d);
      ASSERT_EQ(got_n, want_n);
      EXPECT_EQ(got, want);
      EXPECT_EQ(got_d, want_d);
    }
  }
  // The index overload of pcl::search::Search goes through the point overload.
  pcl::Indices got;
  std::vector<float> got_d;
  ASSERT_EQ(direct.nearestKSearch(10, 1, got, got_d), 1);
  EXPECT_EQ(got[0], 10);
  EXPECT_EQ(got_d[0], 0.0f);
}

TEST(DirectKdTree, TheGridAnswersAsTheTreeDoesWithinReach) {
  // Queries near the cloud, on a cell boundary, at the reach, and far away. Within the reach
  // the grid's answer is the tree's point and float distance; beyond 1.25 reach it is a
  // distance ICP drops.
  const Cloud::Ptr cloud = RandomCloud(2000, 5);
  Cloud queries = *RandomCloud(400, 6);
  for (float x : {-0.3f, -0.1f, 0.0f, 0.02f, 0.1f, 0.3f}) queries.push_back(pcl::PointXYZ(x, 0.01f, -0.02f));
  for (int i = 0; i < 50; ++i) {  // at exactly 1 cm from a cloud point, along x
    const pcl::PointXYZ& p = (*cloud)[i * 7 + 1];
    if (std::isfinite(p.x)) queries.push_back(pcl::PointXYZ(p.x + 0.01f, p.y, p.z));
  }
  DirectKdTree tree;
  tree.setInputCloud(cloud);
  int near = 0, far = 0;
  for (const float reach : {0.004f, 0.01f, 0.05f}) {
    DirectKdTree grid(reach);
    grid.setInputCloud(cloud);
    for (const auto& q : queries) {
      if (!std::isfinite(q.x)) continue;
      pcl::Indices want, got;
      std::vector<float> want_d, got_d;
      ASSERT_EQ(tree.nearestKSearch(q, 1, want, want_d), 1);
      ASSERT_EQ(grid.nearestKSearch(q, 1, got, got_d), 1);
      if (want_d[0] <= 1.25f * 1.25f * reach * reach * 0.999f) {
        ++near;
        EXPECT_EQ(got, want) << "reach " << reach << " query " << q;
        EXPECT_EQ(got_d, want_d) << "reach " << reach << " query " << q;
      } else {
        ++far;
        EXPECT_GT(got_d[0], reach * reach) << "reach " << reach << " query " << q;
      }
    }
    // k > 1 is the tree's.
    pcl::Indices want, got;
    std::vector<float> want_d, got_d;
    grid.nearestKSearch(queries[0], 5, got, got_d);
    tree.nearestKSearch(queries[0], 5, want, want_d);
    EXPECT_EQ(got, want);
  }
  EXPECT_GT(near, 600);
  EXPECT_GT(far, 10);
}

// The grid tree's single nearest for `query` on a cloud of `points`: (index, squared distance).
std::pair<pcl::index_t, float> GridNearest(const std::vector<pcl::PointXYZ>& points, float reach,
                                           const pcl::PointXYZ& query) {
  auto cloud = std::make_shared<Cloud>();
  for (const auto& p : points) cloud->push_back(p);
  DirectKdTree grid(reach);
  grid.setInputCloud(cloud);
  pcl::Indices got;
  std::vector<float> got_d;
  EXPECT_EQ(grid.nearestKSearch(query, 1, got, got_d), 1);
  if (got.size() != 1) return {-1, 0.0f};
  return {got[0], got_d[0]};
}

TEST(DirectKdTree, AmongEquidistantPointsTheGridAnswersTheFirst) {
  // 4 mm cells from x = -3 mm: the query's cell holds point 2 and is searched before the next
  // cell, which holds point 1 at the same distance.
  const auto [index, squared_distance] = GridNearest(
      {{0.5f, 0.0f, 0.0f}, {0.003f, 0.0f, 0.0f}, {-0.003f, 0.0f, 0.0f}}, 0.004f, {0.0f, 0.0f, 0.0f});
  EXPECT_EQ(index, 1);
  EXPECT_EQ(squared_distance, 0.003f * 0.003f);
}

TEST(DirectKdTree, ACloudTooWideForTheGridStillAnswers) {
  // 2 km across at 1 mm cells: no grid, the tree answers.
  const auto [index, squared_distance] = GridNearest(
      {{-1000.0f, 0.0f, 0.0f}, {1000.0f, 1000.0f, 1000.0f}, {0.0f, 0.0f, 0.0005f}}, 0.001f, {0.0f, 0.0f, 0.0f});
  EXPECT_EQ(index, 2);
  EXPECT_EQ(squared_distance, 0.0005f * 0.0005f);
}

TEST(DirectKdTree, RadiusSearchFindsWhatPclsKdTreeFinds) {
  const Cloud::Ptr cloud = RandomCloud(2000, 3);
  const Cloud::Ptr queries = RandomCloud(200, 4);
  pcl::search::KdTree<pcl::PointXYZ> reference;
  reference.setInputCloud(cloud);
  DirectKdTree direct;
  direct.setInputCloud(cloud);
  for (const unsigned max_nn : {0u, 4u}) {
    for (const auto& q : *queries) {
      if (!std::isfinite(q.x)) continue;
      pcl::Indices want, got;
      std::vector<float> want_d, got_d;
      const int want_n = reference.radiusSearch(q, 0.02, want, want_d, max_nn);
      const int got_n = direct.radiusSearch(q, 0.02, got, got_d, max_nn);
      ASSERT_EQ(got_n, want_n);
      EXPECT_EQ(got_d, want_d);
      if (max_nn == 0) {
        EXPECT_EQ(got, want);  // with a cap, equidistant points may differ
      }
    }
  }
}

TEST(DirectKdTree, IndicesRestrictTheSearchAndAnswersIndexTheWholeCloud) {
  const Cloud::Ptr cloud = RandomCloud(500, 5);
  auto odd = std::make_shared<pcl::Indices>();
  for (int i = 1; i < 500; i += 2) odd->push_back(i);
  pcl::search::KdTree<pcl::PointXYZ> reference;
  reference.setInputCloud(cloud, odd);
  DirectKdTree direct;
  direct.setInputCloud(cloud, odd);
  for (int i = 0; i < 500; i += 2) {
    if (!std::isfinite((*cloud)[i].x)) continue;
    pcl::Indices want, got;
    std::vector<float> want_d, got_d;
    reference.nearestKSearch((*cloud)[i], 3, want, want_d);
    direct.nearestKSearch((*cloud)[i], 3, got, got_d);
    EXPECT_EQ(got, want);
    for (const auto j : got) EXPECT_EQ(j % 2, 1);
  }
}

TEST(DirectKdTree, AnEmptyOrAllNanCloudFindsNothing) {
  DirectKdTree direct;
  pcl::Indices got{7};
  std::vector<float> got_d{1.0f};
  EXPECT_EQ(direct.nearestKSearch(pcl::PointXYZ(0, 0, 0), 1, got, got_d), 0);
  EXPECT_TRUE(got.empty());
  auto nan_cloud = std::make_shared<Cloud>();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  nan_cloud->push_back(pcl::PointXYZ(nan, nan, nan));
  direct.setInputCloud(nan_cloud);
  EXPECT_EQ(direct.nearestKSearch(pcl::PointXYZ(0, 0, 0), 1, got, got_d), 0);
  EXPECT_EQ(direct.radiusSearch(pcl::PointXYZ(0, 0, 0), 1.0, got, got_d), 0);
}

}  // namespace
}  // namespace lrod::discovery
