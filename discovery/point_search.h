#pragma once
// A drop-in pcl::search::KdTree for the hot loops that ask one point at a time (ICP's
// correspondences). Include only from the few .cc files that use
// PCL registration or filters.

#include <memory>
#include <vector>

#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

namespace lrod::discovery {

// The same exact FLANN index as pcl::KdTreeFLANN (one k-d tree, 15 points per leaf, points with
// a non-finite coordinate left out), queried directly one point at a time. PCL's tree answers
// each single query through FLANN's batch search, which opens an OpenMP parallel region per
// query; in ICP that cost more than the search itself (futex system calls, libgomp spinning;
// BENCHMARKS.md, session 5). Answers are those of pcl::search::KdTree: k nearest, sorted, by
// index into the input cloud.
class DirectKdTree : public pcl::search::KdTree<pcl::PointXYZ> {
 public:
  using Ptr = std::shared_ptr<DirectKdTree>;
  DirectKdTree();

  void setInputCloud(const PointCloudConstPtr& cloud,
                     const IndicesConstPtr& indices = IndicesConstPtr()) override;

  using pcl::search::KdTree<pcl::PointXYZ>::nearestKSearch;
  int nearestKSearch(const pcl::PointXYZ& point, int k, pcl::Indices& k_indices,
                     std::vector<float>& k_sqr_distances) const override;

  using pcl::search::KdTree<pcl::PointXYZ>::radiusSearch;
  int radiusSearch(const pcl::PointXYZ& point, double radius, pcl::Indices& k_indices,
                   std::vector<float>& k_sqr_distances, unsigned int max_nn = 0) const override;

 private:
  using Index = flann::KDTreeSingleIndex<flann::L2_Simple<float>>;
  std::vector<float> coordinates_;  // x, y, z of every finite point, the index's data
  std::vector<pcl::index_t> cloud_index_;  // the input cloud's index of each row of coordinates_
  std::unique_ptr<Index> index_;
};

}  // namespace lrod::discovery
