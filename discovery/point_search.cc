#include "discovery/point_search.h"

#include <algorithm>
#include <cmath>

#include <flann/util/result_set.h>

namespace lrod::discovery {
namespace {

// What pcl::KdTreeFLANN searches with: exact (eps 0), no limit on the leaves checked.
const flann::SearchParams kExact(-1, 0.0f);

template <typename ResultSet>
int CopyResults(ResultSet& results, const std::vector<pcl::index_t>& cloud_index,
                pcl::Indices& k_indices, std::vector<float>& k_sqr_distances) {
  const size_t n = results.size();
  std::vector<size_t> rows(n);
  k_sqr_distances.resize(n);
  results.copy(rows.data(), k_sqr_distances.data(), n, /*sorted=*/true);
  k_indices.resize(n);
  for (size_t i = 0; i < n; ++i) k_indices[i] = cloud_index[rows[i]];
  return static_cast<int>(n);
}

}  // namespace

DirectKdTree::DirectKdTree() : pcl::search::KdTree<pcl::PointXYZ>(/*sorted=*/true) {}

void DirectKdTree::setInputCloud(const PointCloudConstPtr& cloud, const IndicesConstPtr& indices) {
  input_ = cloud;
  indices_ = indices;
  coordinates_.clear();
  cloud_index_.clear();
  index_.reset();
  if (!cloud) return;
  auto add = [&](pcl::index_t i) {
    const pcl::PointXYZ& p = (*cloud)[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return;
    coordinates_.insert(coordinates_.end(), {p.x, p.y, p.z});
    cloud_index_.push_back(i);
  };
  if (indices) {
    for (const pcl::index_t i : *indices) add(i);
  } else {
    for (pcl::index_t i = 0; i < static_cast<pcl::index_t>(cloud->size()); ++i) add(i);
  }
  if (cloud_index_.empty()) return;
  index_ = std::make_unique<Index>(
      flann::Matrix<float>(coordinates_.data(), cloud_index_.size(), 3), flann::KDTreeSingleIndexParams(15));
  index_->buildIndex();
}

int DirectKdTree::nearestKSearch(const pcl::PointXYZ& point, int k, pcl::Indices& k_indices,
                                 std::vector<float>& k_sqr_distances) const {
  k_indices.clear();
  k_sqr_distances.clear();
  if (!index_ || k <= 0) return 0;
  const float query[3] = {point.x, point.y, point.z};
  flann::KNNSimpleResultSet<float> results(std::min<size_t>(static_cast<size_t>(k), cloud_index_.size()));
  index_->findNeighbors(results, query, kExact);
  return CopyResults(results, cloud_index_, k_indices, k_sqr_distances);
}

int DirectKdTree::radiusSearch(const pcl::PointXYZ& point, double radius, pcl::Indices& k_indices,
                               std::vector<float>& k_sqr_distances, unsigned int max_nn) const {
  k_indices.clear();
  k_sqr_distances.clear();
  if (!index_ || !(radius >= 0.0)) return 0;
  const float query[3] = {point.x, point.y, point.z};
  const float squared = static_cast<float>(radius * radius);
  if (max_nn == 0 || max_nn >= cloud_index_.size()) {
    flann::RadiusResultSet<float> results(squared);
    index_->findNeighbors(results, query, kExact);
    return CopyResults(results, cloud_index_, k_indices, k_sqr_distances);
  }
  flann::KNNRadiusResultSet<float> results(squared, max_nn);
  index_->findNeighbors(results, query, kExact);
  return CopyResults(results, cloud_index_, k_indices, k_sqr_distances);
}

}  // namespace lrod::discovery
