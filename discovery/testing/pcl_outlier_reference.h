#pragma once
// The reference that StatisticalInliers (discovery/outlier_filter.h) must equal: PCL's
// statistical outlier removal, called as ModelMerger::Finish called it before. Header-only;
// for the outlier filter's test and bench (it includes PCL's filter headers).

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace lrod::discovery::testing {

// The indices (ascending) of the points that pcl::StatisticalOutlierRemoval keeps.
inline std::vector<uint32_t> PclStatisticalInliers(const std::vector<Eigen::Vector3f>& points,
                                                   int neighbours, double stddev_mul) {
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(points.size());
  for (const auto& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> filter;
  filter.setInputCloud(cloud);
  filter.setMeanK(neighbours);
  filter.setStddevMulThresh(stddev_mul);
  pcl::Indices kept;
  filter.filter(kept);
  return std::vector<uint32_t>(kept.begin(), kept.end());
}

}  // namespace lrod::discovery::testing
