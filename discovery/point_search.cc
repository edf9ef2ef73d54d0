#include "discovery/point_search.h"

#include <algorithm>
#include <cmath>
#include <limits>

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

DirectKdTree::DirectKdTree(float grid_reach)
    : pcl::search::KdTree<pcl::PointXYZ>(/*sorted=*/true), grid_reach_(grid_reach),
      cell_size_(grid_reach / kGridRings) {}

void DirectKdTree::setInputCloud(const PointCloudConstPtr& cloud, const IndicesConstPtr& indices) {
  input_ = cloud;
  indices_ = indices;
  coordinates_.clear();
  cloud_index_.clear();
  index_.reset();
  grid_dims_[0] = grid_dims_[1] = grid_dims_[2] = 0;
  cell_start_.clear();
  grid_rows_.clear();
  grid_points_.clear();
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
  if (grid_reach_ > 0.0f) BuildGrid();
}

void DirectKdTree::BuildGrid() {
  const size_t n = cloud_index_.size();
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = coordinates_[a];
  for (size_t r = 0; r < n; ++r) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], coordinates_[3 * r + a]);
      hi[a] = std::max(hi[a], coordinates_[3 * r + a]);
    }
  }
  size_t cells = 1;
  int dims[3];
  for (int a = 0; a < 3; ++a) {
    const double span = (static_cast<double>(hi[a]) - lo[a]) / cell_size_;
    if (!(span < 1e6)) return;
    dims[a] = static_cast<int>(span) + 1;
    cells *= static_cast<size_t>(dims[a]);
    if (cells > kMaxGridCells) return;
  }
  std::copy(lo, lo + 3, grid_origin_);
  std::copy(dims, dims + 3, grid_dims_);
  std::vector<uint32_t> cell_of(n);
  cell_start_.assign(cells + 1, 0);
  for (size_t r = 0; r < n; ++r) {
    size_t cell = 0;
    for (int a = 2; a >= 0; --a) {
      const int c = std::clamp(static_cast<int>(std::floor((coordinates_[3 * r + a] - lo[a]) / cell_size_)), 0,
                               dims[a] - 1);
      cell = cell * static_cast<size_t>(dims[a]) + static_cast<size_t>(c);
    }
    cell_of[r] = static_cast<uint32_t>(cell);
    ++cell_start_[cell + 1];
  }
  for (size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  grid_rows_.resize(n);
  grid_points_.resize(3 * n);
  std::vector<uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t r = 0; r < n; ++r) {  // ascending rows, so each cell's rows stay ascending
    const uint32_t slot = fill[cell_of[r]]++;
    grid_rows_[slot] = static_cast<uint32_t>(r);
    std::copy(&coordinates_[3 * r], &coordinates_[3 * r] + 3, &grid_points_[3 * slot]);
  }
}

int64_t DirectKdTree::GridNearest(const float query[3], float* squared_distance) const {
  int centre[3];
  for (int a = 0; a < 3; ++a) {
    const float c = std::floor((query[a] - grid_origin_[a]) / cell_size_);
    // More than kSearchedRings cells from every cell along this axis: nothing near.
    if (!(c >= static_cast<float>(-kSearchedRings) && c < static_cast<float>(grid_dims_[a] + kSearchedRings))) {
      return kNoneNear;
    }
    centre[a] = static_cast<int>(c);
  }
  float best = std::numeric_limits<float>::infinity();
  int64_t best_row = -1;
  auto scan = [&](uint32_t begin, uint32_t end) {
    for (uint32_t k = begin; k < end; ++k) {
      const float* p = &grid_points_[3 * k];
      // FLANN's L2_Simple, term by term in the same order: the same float.
      const float dx = p[0] - query[0], dy = p[1] - query[1], dz = p[2] - query[2];
      float d = 0.0f;
      d += dx * dx;
      d += dy * dy;
      d += dz * dz;
      if (d < best || (d == best && grid_rows_[k] < best_row)) {
        best = d;
        best_row = grid_rows_[k];
      }
    }
  };
  // Cubes of cells around the query's, one ring at a time: after ring r every point within
  // r cells' width of the query has been seen. Accept a little inside that, so that a cell
  // index rounded at a boundary cannot have hidden a nearer point.
  for (int ring = 1; ring <= kSearchedRings; ++ring) {
    for (int z = std::max(0, centre[2] - ring); z <= std::min(grid_dims_[2] - 1, centre[2] + ring); ++z) {
      const bool z_face = z == centre[2] - ring || z == centre[2] + ring;
      for (int y = std::max(0, centre[1] - ring); y <= std::min(grid_dims_[1] - 1, centre[1] + ring); ++y) {
        const bool face = z_face || y == centre[1] - ring || y == centre[1] + ring;
        const size_t row_of_cells = (static_cast<size_t>(z) * grid_dims_[1] + y) * grid_dims_[0];
        const int x0 = std::max(0, centre[0] - ring), x1 = std::min(grid_dims_[0] - 1, centre[0] + ring);
        if (x0 > x1) continue;
        if (ring == 1 || face) {
          // The whole row of cells, contiguous in grid_rows_.
          scan(cell_start_[row_of_cells + x0], cell_start_[row_of_cells + x1 + 1]);
        } else {
          // Inside the cube's faces only its two end cells are new.
          if (x0 == centre[0] - ring) scan(cell_start_[row_of_cells + x0], cell_start_[row_of_cells + x0 + 1]);
          if (x1 == centre[0] + ring) scan(cell_start_[row_of_cells + x1], cell_start_[row_of_cells + x1 + 1]);
        }
      }
    }
    const float settled = static_cast<float>(ring) * cell_size_ * (1.0f - 1e-4f);
    if (best_row >= 0 && best <= settled * settled) {
      *squared_distance = best;
      return best_row;
    }
  }
  return kNoneNear;
}

int DirectKdTree::nearestKSearch(const pcl::PointXYZ& point, int k, pcl::Indices& k_indices,
                                 std::vector<float>& k_sqr_distances) const {
  k_indices.clear();
  k_sqr_distances.clear();
  if (!index_ || k <= 0) return 0;
  const float query[3] = {point.x, point.y, point.z};
  if (k == 1 && grid_dims_[0] > 0) {
    float squared_distance = 0.0f;
    const int64_t row = GridNearest(query, &squared_distance);
    if (row == kNoneNear) {  // the first point, at no distance ICP keeps
      k_indices.assign(1, cloud_index_[0]);
      k_sqr_distances.assign(1, std::numeric_limits<float>::infinity());
      return 1;
    }
    k_indices.assign(1, cloud_index_[static_cast<size_t>(row)]);
    k_sqr_distances.assign(1, squared_distance);
    return 1;
  }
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
