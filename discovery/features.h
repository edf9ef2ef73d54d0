#pragma once
// The per-candidate descriptors that the constraints read (paper §VI-C..E), computed once and
// cached in Candidate::features: joint LAB colour histograms (Θapp), FPFH on voxel centres (Θ3D),
// PCA extent and the shape features of [16] (Θsize, Θshape, Θplanar), and a voxel occupancy
// grid (Θstatic). Pure functions; PCL and OpenCV stay inside features.cc.

#include <array>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "discovery/candidate.h"

namespace lrod::discovery {

// One FPFH computation: voxel-grid the world-frame points, estimate normals on the voxel
// centroids, compute FPFH [18] on them. The computation is our own, equal to PCL's
// NormalEstimation + FPFHEstimation on the same cloud (features_test checks it against PCL), but
// several times faster on small clouds: one grid-based pair enumeration instead of a kd-tree
// search per point and stage, each pair's features computed once, the atan2 binned by
// comparisons. Measured on a 2,000-point box seen across a corner (417 voxels): ~0.6 ms for all
// local features, of which ~55 us are everything but FPFH; with 2 mm noise on every axis (783
// voxels) ~1.5 ms (best of repeated batches on the shared 2-core build machine).
//
// Radii: the normal neighbourhood must reach the adjacent voxels (2 x voxel: ~12 neighbours on a
// surface), and the FPFH neighbourhood must be larger than the normal one. Open3D's registration
// pipeline uses 5 x voxel for FPFH; the cost grows with the neighbourhood (k ~ r^2, ~125 voxel
// neighbours at 5 x on a 12 cm box against ~33 at 2.5 x, about 3x the time), and Θ3D compares
// whole candidates rather than registering them, so the default is 2.5 x voxel (an FPFH then
// summarises 2 x 2.5 = 5 voxels around its centre through its neighbours' SPFH).
struct FpfhOptions {
  float voxel_size = 0.01f;       // metres, > 0. Default 1 cm (the paper's local step).
  float normal_radius = 0.02f;    // metres, > 0. Default 2 x voxel_size.
  float feature_radius = 0.025f;  // metres, > normal_radius. Default 2.5 x voxel_size.
  // Keep at most this many descriptors, evenly spread: entries k * n / max of the n computed,
  // k = 0..max-1 (the subset Θ3D takes with the same max_descriptors, so its answers do not
  // change). 0 = all. Default 0. The global step sets Θ3D's max_descriptors: a partial model's
  // 3 mm set has thousands of descriptors (about 1.4 MB), of which Θ3D reads 128. The local
  // step does the same when it is left at 0 (pipeline::NodeFeatures).
  int max_descriptors = 0;

  // {v, 2v, 2.5v}.
  static FpfhOptions ForVoxelSize(float voxel_size);
  absl::Status Validate() const;  // messages name the field, e.g. "feature_radius must ..."
};
void to_json(nlohmann::json& j, const FpfhOptions& o);
void from_json(const nlohmann::json& j, FpfhOptions& o);

// Which descriptors ComputeFeatures fills. Defaults: the local step's (paper §VII-A).
struct FeatureOptions {
  bool lab_histogram_6 = true;    // 6 bins per channel, Θapp of Θlocal. Default true.
  bool lab_histogram_10 = false;  // 10 bins per channel, Θapp of Θglobal. Default false.
  bool fpfh_local = true;         // FPFH on 1 cm voxels, Θ3D of Θlocal. Default true.
  bool fpfh_global = false;       // FPFH on 3 mm voxels, Θ3D of Θglobal. Default false.
  bool geometry = true;           // extent, shape features, eigenvalues, centroid. Default true.
  // Points (every k-th) the search for the box of the extent looks at (ComputeGeometry); 0
  // measures along the principal axes. Default 256 (a candidate's extent, 18k of them in two
  // minutes of stream); the global step's 2048 (its partial models, a few hundred).
  int box_search_points = 256;
  // Voxel size of the Θstatic occupancy grid, metres; 0 skips it. Default 0.02 (2 cm, the
  // default of the static constraint).
  float occupancy_voxel_size = 0.02f;
  // The mean LAB colour (the global step's colour blocking). Default false.
  bool mean_lab = false;
  // Θcolocated's trimmed box at this trim, in [0, 0.25); negative skips it. Default -1.
  float trimmed_box_fraction = -1.0f;
  // Parameters of the two FPFH computations. Defaults {1 cm, 2 cm, 2.5 cm} and
  // {3 mm, 6 mm, 7.5 mm}.
  FpfhOptions local_fpfh = FpfhOptions::ForVoxelSize(0.01f);
  FpfhOptions global_fpfh = FpfhOptions::ForVoxelSize(0.003f);

  // The local step's descriptors (the defaults).
  static FeatureOptions Local() { return FeatureOptions{}; }
  // The global step's: 10-bin histogram, mean LAB, 3 mm FPFH, geometry; no occupancy grid.
  static FeatureOptions Global();
  absl::Status Validate() const;
};
void to_json(nlohmann::json& j, const FeatureOptions& o);
void from_json(const nlohmann::json& j, FeatureOptions& o);

// Computes every descriptor `options` asks for and stores it in c.features, replacing what was
// there. Thread-compatible: different candidates may be computed on different threads.
// Deterministic. A candidate without points gets empty descriptors (marked computed).
void ComputeFeatures(Candidate& c, const FeatureOptions& options);
// The same, but only for the descriptors that are absent (histogram empty, FPFH voxel_size 0 or
// different from the one asked for, geometry not computed, occupancy of another voxel size).
void ComputeMissingFeatures(Candidate& c, const FeatureOptions& options);

// --- The building blocks, for the constraints' slow paths and for tests. ---

// The candidate's world-frame points: points_world, or pose * points_camera when points_world
// is empty (then computed into `scratch`, which the result may refer to).
const std::vector<Eigen::Vector3f>& WorldPoints(const Candidate& c,
                                                std::vector<Eigen::Vector3f>& scratch);
// The candidate's camera-frame points: points_camera, or pose^-1 * points_world.
const std::vector<Eigen::Vector3f>& CameraPoints(const Candidate& c,
                                                 std::vector<Eigen::Vector3f>& scratch);

// Mean of RGB colours, converted to OpenCV's 8-bit LAB (zero when `colors` is empty).
Eigen::Vector3f MeanLab(std::span<const std::array<uint8_t, 3>> colors);

// Per axis, the trim and 1 - trim quantiles of the finite `points` (entries floor(trim * n) and
// n - 1 - floor(trim * n) of the sorted values), into lo and hi; false when fewer than 3
// points. trim in [0, 0.5).
bool TrimmedBounds(std::span<const Eigen::Vector3f> points, float trim, Eigen::Vector3f* lo,
                   Eigen::Vector3f* hi);

// Joint LAB histogram of RGB colours, normalised to sum 1 (all zeros when `colors` is empty).
// LAB is OpenCV's 8-bit conversion (L scaled to 0..255, a and b offset by 128); channel value v
// falls in bin v * bins / 256; entry (l * bins + a) * bins + b. bins in [1, 64].
std::vector<float> LabHistogram(std::span<const std::array<uint8_t, 3>> colors, int bins);

// FPFH descriptors (each normalised to sum 1) on the voxel centroids of `points` (world frame),
// normals oriented towards `viewpoint`. Voxels whose normal or descriptor cannot be estimated
// (too few neighbours) are dropped. Result voxel_size = options.voxel_size.
FpfhSet ComputeFpfh(std::span<const Eigen::Vector3f> points, const Eigen::Vector3f& viewpoint,
                    const FpfhOptions& options);

// Centroids of the occupied cells of a voxel grid (cell = floor(p / voxel_size)), in ascending
// key order (see VoxelOccupancy). The paper's "voxel centres"; the centroid lies on the surface,
// which the normals need.
std::vector<Eigen::Vector3f> VoxelCentroids(std::span<const Eigen::Vector3f> points,
                                            float voxel_size);
// Coloured points averaged per voxel (the cells of VoxelCentroids), added a batch at a time,
// so that merging many clouds holds one entry per occupied cell rather than every point (the
// partial and object models). Each cell's centroid is the mean of the points added to it,
// summed in double per batch and then across batches (so up to the last bits of a double,
// whatever the batches), and its colour the rounded mean of integer sums (exact up to 16.8
// million points in one cell). Non-finite points are skipped; a voxel_size that is not > 0
// leaves the grid empty.
class VoxelColorGrid {
 public:
  explicit VoxelColorGrid(float voxel_size) : voxel_size_(voxel_size) {}
  // Adds transform * points[i] with colors[i] (grey where colors is shorter).
  void Add(std::span<const Eigen::Vector3f> points, std::span<const std::array<uint8_t, 3>> colors,
           const Eigen::Isometry3f& transform = Eigen::Isometry3f::Identity());
  size_t cells() const { return cells_.size(); }
  // The centroid and mean colour of every occupied cell, in ascending key order.
  void Extract(std::vector<Eigen::Vector3f>& points, std::vector<std::array<uint8_t, 3>>& colors) const;

 private:
  struct Cell {
    uint64_t key = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::array<uint32_t, 3> color_sum = {0, 0, 0};
    uint32_t count = 0;
  };
  float voxel_size_;
  std::vector<Cell> cells_;  // ascending key
};

// The key of the cell of `p` on a grid of `voxel_size` metres, as ComputeOccupancy packs it.
uint64_t OccupancyKey(const Eigen::Vector3f& p, float voxel_size);
// The occupied cells, as sorted unique keys.
VoxelOccupancy ComputeOccupancy(std::span<const Eigen::Vector3f> points, float voxel_size);
// Number of keys present in both (sorted unique) sets.
size_t CountCommonKeys(std::span<const uint64_t> a, std::span<const uint64_t> b);
// Number of keys of `from` with a key of `to` (both sorted unique) at most `tolerance` cells
// away on every axis (Chebyshev distance); tolerance 0 is CountCommonKeys. tolerance in [0, 3].
size_t CountKeysNear(std::span<const uint64_t> from, std::span<const uint64_t> to, int tolerance);
// Θstatic's overlap of two occupancy key sets: the share of the smaller set's cells with a cell
// of the other within `tolerance` cells (of equal sizes, the larger share of either way). 0 when
// one is empty.
double OccupancyOverlap(std::span<const uint64_t> a, std::span<const uint64_t> b, int tolerance);
// The integer cell coordinates of an occupancy key, as OccupancyKey packed them (floor(x /
// voxel_size) and so on).
Eigen::Vector3i OccupancyCell(uint64_t key);
// Keys of the cells `shift` cells further along each axis: the occupancy of the points moved by
// shift * voxel_size. Translation keeps the keys sorted.
void ShiftOccupancyKeys(const Eigen::Vector3i& shift, std::vector<uint64_t>& keys);

// PCA of `points`: Lalonde shape features, eigenvalues, centroid, num_points, axis-aligned
// bounds; geometry_computed = true. Other fields of `features` are left alone. The extent
// (descending) is measured along the sides of the box whose sides lie along the points'
// surfaces, found by turning the principal axes (to a degree, about each axis, on a sample of
// `box_search_points`; 0 keeps the principal axes): a box seen across a corner spreads most
// along its diagonal, not its sides.
//
// Shape features: [16] (Lalonde et al. 2006) defines its saliencies on the eigenvalues of the
// covariance matrix themselves (scatter l3, linear l1 - l2, surface l2 - l3), not on their square
// roots (the standard deviations, which Demantke et al. 2011 use instead). We keep the
// eigenvalues, as [16] does, and divide by l1 so the three features are scale free and sum to 1.
// Consequence: a flat a x b rectangle (a >= b) has linearity 1 - (b/a)^2, so elongation shows
// only near 1 (aspect 3:1 -> 0.89, 5:1 -> 0.96); Θshape's defaults are set for that.
// Fewer than 2 distinct points: eigenvalues 0 and all three features 0.
void ComputeGeometry(std::span<const Eigen::Vector3f> points, CandidateFeatures& features,
                     int box_search_points = FeatureOptions{}.box_search_points);

// Chi-squared distance 0.5 * sum (a-b)^2 / (a+b) over entries with a+b > 0; in [0, 1] for two
// histograms that each sum to 1. Sizes must match (otherwise 1 is returned).
double ChiSquaredDistance(std::span<const float> a, std::span<const float> b);

// c.features when its geometry is computed; otherwise ComputeGeometry of c's world points into
// `scratch` (the constraints' slow path: the candidate is never modified).
const CandidateFeatures& GeometryOf(const Candidate& c, CandidateFeatures& scratch);
// The cached occupancy grid when it has this voxel size, else one computed into `scratch`.
const VoxelOccupancy& OccupancyOf(const Candidate& c, float voxel_size, VoxelOccupancy& scratch);

// Pointers to the cached descriptors for a bin count / voxel size, or nullptr when absent.
const std::vector<float>* CachedLabHistogram(const CandidateFeatures& f, int bins);
const FpfhSet* CachedFpfh(const CandidateFeatures& f, float voxel_size);

namespace internal {
// Sorts (cell key, point index) pairs, given in ascending index order, by key then index: what
// std::sort gives, faster. The keys of one candidate or model span few cells, so their three
// 21-bit coordinates are re-packed relative to their minimum into at most 32 bits and radix
// sorted, 8 bits a pass; wider spans (and small inputs) go to std::sort. For the voxel grids
// and FPFH's neighbour search (features.cc), exposed for its test.
void SortByKeyThenIndex(std::vector<std::pair<uint64_t, uint32_t>>& cells);
}  // namespace internal

}  // namespace lrod::discovery
