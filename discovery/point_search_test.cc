#include "discovery/point_search.h"

#include <cmath>
#include <limits>
#include <random>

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
