#pragma once
// A drop-in pcl::search::KdTree for the hot loops that ask one point at a time (ICP's
// correspondences). Include only from the few .cc files that use
// PCL registration or filters.

#include <cstddef>
#include <cstdint>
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
//
// With a grid reach r > 0 the tree serves ICP with a maximum correspondence distance of at
// most r, which drops every correspondence farther than that. A single-nearest query (k = 1,
// ICP's only kind) looks on a grid of cells of side r / kGridRings over the cloud, in cubes of
// cells around the query's, one ring wider at a time: once the nearest point seen is nearer than
// the cube's inner half-width, no unseen point can be nearer, and it is the tree's answer (the
// same point and the same float distance; among points at exactly the same distance, the first
// in the cloud, where the tree answers the first it meets). A query with no point within
// kSearchedRings rings (1.25 r) gets the cloud's first point at an infinite distance instead:
// not the nearest, but what ICP drops either way, as it drops the nearest. Other queries (k > 1,
// radius) go to the tree. No grid when the cloud's box would need more than kMaxGridCells cells.
class DirectKdTree : public pcl::search::KdTree<pcl::PointXYZ> {
 public:
  using Ptr = std::shared_ptr<DirectKdTree>;
  static constexpr size_t kMaxGridCells = size_t{1} << 21;
  static constexpr int kGridRings = 4;                   // cells across the reach
  static constexpr int kSearchedRings = kGridRings + 1;  // beyond the reach, for rounding
  // grid_reach: metres, 0 = no grid. Default 0.
  explicit DirectKdTree(float grid_reach = 0.0f);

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
  void BuildGrid();
  // The nearest row within kSearchedRings rings (its squared distance in *squared_distance), or
  // kNoneNear.
  static constexpr int64_t kNoneNear = -1;
  int64_t GridNearest(const float query[3], float* squared_distance) const;

  std::vector<float> coordinates_;  // x, y, z of every finite point, the index's data
  std::vector<pcl::index_t> cloud_index_;  // the input cloud's index of each row of coordinates_
  std::unique_ptr<Index> index_;

  float grid_reach_;
  float cell_size_;
  float grid_origin_[3] = {0, 0, 0};
  int grid_dims_[3] = {0, 0, 0};       // 0: no grid
  std::vector<uint32_t> cell_start_;   // rows of cell c: grid_rows_[cell_start_[c] .. [c + 1])
  std::vector<uint32_t> grid_rows_;    // rows of coordinates_, by cell, ascending within one
  std::vector<float> grid_points_;     // x, y, z of grid_rows_, in that order
};

}  // namespace lrod::discovery
