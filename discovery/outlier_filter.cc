#include "discovery/outlier_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace lrod::discovery {
namespace {

// The grid's cells are enlarged until their count fits (a long, thin model).
constexpr size_t kMaxCells = size_t{1} << 21;
// A bound on how far a point may lie outside the cell its rounded coordinates put it in, and on
// the rounding of a squared distance: the search looks on until the k-th nearest is clearly
// nearer than anything unseen, never stopping early because of rounding.
constexpr float kSlackMetres = 1e-5f;
constexpr float kSlackRelative = 1e-5f;

struct Grid {
  float origin[3] = {0, 0, 0};
  float cell = 0;
  int dims[3] = {0, 0, 0};
  std::vector<uint32_t> cell_start;  // points of cell c: rows [cell_start[c], cell_start[c + 1])
  std::vector<Eigen::Vector3f> rows; // the points, by cell, ascending index within a cell
  std::vector<int> point_cell[3];    // each point's cell coordinates

  size_t Index(int x, int y, int z) const {
    return (static_cast<size_t>(z) * static_cast<size_t>(dims[1]) + static_cast<size_t>(y)) *
               static_cast<size_t>(dims[0]) +
           static_cast<size_t>(x);
  }
};

Grid BuildGrid(std::span<const Eigen::Vector3f> points, float cell_size) {
  Grid grid;
  Eigen::Vector3f lo = points[0], hi = points[0];
  for (const Eigen::Vector3f& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  float cell = cell_size;
  for (;;) {
    size_t cells = 1;
    for (int a = 0; a < 3; ++a) {
      grid.dims[a] = static_cast<int>(std::floor((hi[a] - lo[a]) / cell)) + 1;
      cells *= static_cast<size_t>(grid.dims[a]);
    }
    if (cells <= kMaxCells) break;
    cell *= 2.0f;
  }
  grid.cell = cell;
  for (int a = 0; a < 3; ++a) {
    grid.origin[a] = lo[a];
    grid.point_cell[a].resize(points.size());
  }
  const size_t cells = static_cast<size_t>(grid.dims[0]) * grid.dims[1] * grid.dims[2];
  std::vector<uint32_t> cell_of(points.size());
  grid.cell_start.assign(cells + 1, 0);
  for (size_t i = 0; i < points.size(); ++i) {
    int c[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = std::clamp(static_cast<int>(std::floor((points[i][a] - grid.origin[a]) / cell)), 0,
                        grid.dims[a] - 1);
      grid.point_cell[a][i] = c[a];
    }
    cell_of[i] = static_cast<uint32_t>(grid.Index(c[0], c[1], c[2]));
    ++grid.cell_start[cell_of[i] + 1];
  }
  std::partial_sum(grid.cell_start.begin(), grid.cell_start.end(), grid.cell_start.begin());
  grid.rows.resize(points.size());
  std::vector<uint32_t> fill(grid.cell_start.begin(), grid.cell_start.end() - 1);
  for (size_t i = 0; i < points.size(); ++i) grid.rows[fill[cell_of[i]]++] = points[i];
  return grid;
}

// The `want` smallest squared distances from a query, ascending: best[0 .. count).
class NearestDistances {
 public:
  explicit NearestDistances(size_t want) : best_(want) {}
  void Clear() { count_ = 0; }
  bool Full() const { return count_ == best_.size(); }
  float Worst() const { return best_[count_ - 1]; }
  float operator[](size_t k) const { return best_[k]; }

  // Offers the points rows[begin, end) for query q.
  void Scan(const Eigen::Vector3f& q, const std::vector<Eigen::Vector3f>& rows, uint32_t begin,
            uint32_t end) {
    const size_t want = best_.size();
    for (uint32_t r = begin; r < end; ++r) {
      const Eigen::Vector3f& p = rows[r];
      // FLANN's L2_Simple: the squares summed in x, y, z order, in float.
      const float dx = q.x() - p.x(), dy = q.y() - p.y(), dz = q.z() - p.z();
      float d = 0.0f;
      d += dx * dx;
      d += dy * dy;
      d += dz * dz;
      size_t j;
      if (count_ < want) {
        j = count_++;
      } else if (d < best_[want - 1]) {
        j = want - 1;  // the worst goes
      } else {
        continue;
      }
      while (j > 0 && best_[j - 1] > d) {
        best_[j] = best_[j - 1];
        --j;
      }
      best_[j] = d;
    }
  }

 private:
  std::vector<float> best_;
  size_t count_ = 0;
};

// Fills `nearest` with the squared distances from `q` (in grid cell `cell`) to its nearest
// points, itself included. The cells are searched in cubes one ring wider at a time; once the
// nearest are found, a row of cells whose every point is farther than the worst of them (by the
// distance from q to the row's cells across y and z, then along x) is skipped.
void FindNearest(const Grid& grid, const Eigen::Vector3f& q, const int cell[3],
                 NearestDistances& nearest) {
  nearest.Clear();
  const float c = grid.cell;
  // Rounding in 1 / c can only widen the rows searched: the slack exceeds it.
  const float inverse_cell = 1.0f / c;
  // Where q lies in its own cell, along each axis.
  float inside[3];
  float margin = std::numeric_limits<float>::infinity();
  int last_ring = 0;  // beyond it the rings hold no cell
  for (int a = 0; a < 3; ++a) {
    inside[a] = std::clamp(q[a] - (grid.origin[a] + static_cast<float>(cell[a]) * c), 0.0f, c);
    margin = std::min({margin, inside[a], c - inside[a]});
    last_ring = std::max({last_ring, cell[a], grid.dims[a] - 1 - cell[a]});
  }
  // A lower bound on the distance from q to any point of the cell `offset` cells away along
  // axis a (with the slack for rounding taken off).
  auto gap = [&](int a, int offset) {
    if (offset == 0) return 0.0f;
    const float g = offset > 0 ? static_cast<float>(offset) * c - inside[a]
                               : static_cast<float>(-offset - 1) * c + inside[a];
    return std::max(0.0f, g - kSlackMetres);
  };
  const std::vector<uint32_t>& start = grid.cell_start;
  for (int ring = 0; ring <= last_ring; ++ring) {
    const int z0 = std::max(0, cell[2] - ring), z1 = std::min(grid.dims[2] - 1, cell[2] + ring);
    const int y0 = std::max(0, cell[1] - ring), y1 = std::min(grid.dims[1] - 1, cell[1] + ring);
    const int x0 = std::max(0, cell[0] - ring), x1 = std::min(grid.dims[0] - 1, cell[0] + ring);
    for (int z = z0; z <= z1; ++z) {
      const bool z_face = std::abs(z - cell[2]) == ring;
      const float gz = gap(2, z - cell[2]);
      if (nearest.Full() && gz * gz >= nearest.Worst() * (1.0f + kSlackRelative)) continue;
      for (int y = y0; y <= y1; ++y) {
        int from = x0, to = x1;
        if (nearest.Full()) {
          // The cells of this row that can hold a nearer point.
          const float gy = gap(1, y - cell[1]);
          const float room = nearest.Worst() * (1.0f + kSlackRelative) - gy * gy - gz * gz;
          if (room <= 0.0f) continue;
          const float reach = std::sqrt(room) + kSlackMetres;
          from = std::max(from, cell[0] - 1 - static_cast<int>((reach - inside[0]) * inverse_cell));
          to = std::min(to, cell[0] + static_cast<int>((reach + inside[0]) * inverse_cell));
        }
        const size_t row = grid.Index(0, y, z);  // the cells of a row are consecutive
        if (z_face || std::abs(y - cell[1]) == ring) {  // a face of the shell: the whole row
          if (from <= to) nearest.Scan(q, grid.rows, start[row + from], start[row + to + 1]);
          continue;
        }
        // Inside the shell's span in y and z: only its two x faces are new.
        const int left = cell[0] - ring, right = cell[0] + ring;
        if (left >= from) nearest.Scan(q, grid.rows, start[row + left], start[row + left + 1]);
        if (right <= to) nearest.Scan(q, grid.rows, start[row + right], start[row + right + 1]);
      }
    }
    if (nearest.Full()) {
      // Every unseen point lies outside the cube of rings 0..ring.
      const float reach = static_cast<float>(ring) * c + margin - kSlackMetres;
      if (reach > 0.0f && nearest.Worst() < reach * reach * (1.0f - kSlackRelative)) return;
    }
  }
}

}  // namespace

std::vector<uint32_t> StatisticalInliers(std::span<const Eigen::Vector3f> points, int neighbours,
                                         double stddev_mul, float cell_size) {
  std::vector<uint32_t> kept(points.size());
  std::iota(kept.begin(), kept.end(), 0u);
  if (neighbours < 1 || points.size() <= static_cast<size_t>(neighbours)) return kept;
  const Grid grid = BuildGrid(points, cell_size);

  // As pcl::StatisticalOutlierRemoval::applyFilterIndices: each point's mean distance to its
  // neighbours (the nearest, at 0, is the point itself): double roots of the float squared
  // distances, summed in double (libpcl_filters' code: cvtss2sd, sqrtsd).
  const size_t want = static_cast<size_t>(neighbours) + 1;
  std::vector<float> mean_distance(points.size());
  NearestDistances nearest(want);
  for (size_t i = 0; i < points.size(); ++i) {
    const int cell[3] = {grid.point_cell[0][i], grid.point_cell[1][i], grid.point_cell[2][i]};
    FindNearest(grid, points[i], cell, nearest);
    double sum = 0.0;
    for (size_t k = 1; k < want; ++k) sum += std::sqrt(static_cast<double>(nearest[k]));
    mean_distance[i] = static_cast<float>(sum / neighbours);
  }
  double sum = 0.0, squares = 0.0;
  for (const float d : mean_distance) {
    sum += d;
    squares += d * d;  // a float product, as PCL's
  }
  const double n = static_cast<double>(points.size());
  const double mean = sum / n;
  const double variance = (squares - sum * sum / n) / (n - 1.0);
  const double threshold = mean + stddev_mul * std::sqrt(variance);
  kept.clear();
  for (size_t i = 0; i < points.size(); ++i) {
    if (!(mean_distance[i] > threshold)) kept.push_back(static_cast<uint32_t>(i));
  }
  return kept;
}

}  // namespace lrod::discovery
