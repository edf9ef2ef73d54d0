#include "discovery/features.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <numbers>
#include <utility>

#include <Eigen/Eigenvalues>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"

namespace lrod::discovery {
namespace {

static_assert(sizeof(std::array<uint8_t, 3>) == 3, "colours must be packed RGB triplets");

// Cell coordinates are packed in 21 bits each, offset so that they are non-negative. Points more
// than 2^20 cells from the origin (21 km at 2 cm, 3 km at 3 mm) alias; no scene is that large.
constexpr int64_t kCellOffset = int64_t{1} << 20;
constexpr uint64_t kCellMask = (uint64_t{1} << 21) - 1;

uint64_t CellKey(const Eigen::Vector3f& p, float inverse_voxel) {
  auto cell = [&](float v) {
    const int64_t c = static_cast<int64_t>(std::floor(static_cast<double>(v) * inverse_voxel));
    return static_cast<uint64_t>(c + kCellOffset) & kCellMask;
  };
  return (cell(p.x()) << 42) | (cell(p.y()) << 21) | cell(p.z());
}

bool Finite(const Eigen::Vector3f& p) { return p.allFinite(); }

}  // namespace

namespace internal {

void SortByKeyThenIndex(std::vector<std::pair<uint64_t, uint32_t>>& cells) {
  const size_t n = cells.size();
  constexpr int kShift[3] = {42, 21, 0};
  uint64_t lo[3] = {kCellMask, kCellMask, kCellMask}, hi[3] = {0, 0, 0};
  for (const auto& cell : cells) {
    for (int a = 0; a < 3; ++a) {
      const uint64_t v = (cell.first >> kShift[a]) & kCellMask;
      lo[a] = std::min(lo[a], v);
      hi[a] = std::max(hi[a], v);
    }
  }
  int bits[3] = {0, 0, 0};
  for (int a = 0; a < 3 && n > 0; ++a) bits[a] = std::bit_width(hi[a] - lo[a]);
  const int total = bits[0] + bits[1] + bits[2];
  if (n < 64 || total > 32) {
    std::sort(cells.begin(), cells.end());
    return;
  }
  // Relative coordinates packed x-major keep the keys' order; a stable radix sort of the input,
  // which is in index order, keeps the indices ascending within a key.
  std::vector<uint32_t> packed(n);
  for (size_t k = 0; k < n; ++k) {
    const uint64_t key = cells[k].first;
    uint32_t p = 0;
    for (int a = 0; a < 3; ++a) {
      p = (p << bits[a]) | static_cast<uint32_t>(((key >> kShift[a]) & kCellMask) - lo[a]);
    }
    packed[k] = p;
  }
  std::vector<uint32_t> order(n), next(n);
  for (size_t k = 0; k < n; ++k) order[k] = static_cast<uint32_t>(k);
  for (int shift = 0; shift < total; shift += 8) {
    std::array<uint32_t, 257> start{};
    for (uint32_t k : order) ++start[((packed[k] >> shift) & 0xFF) + 1];
    for (int b = 0; b < 256; ++b) start[b + 1] += start[b];
    for (uint32_t k : order) next[start[(packed[k] >> shift) & 0xFF]++] = k;
    order.swap(next);
  }
  std::vector<std::pair<uint64_t, uint32_t>> sorted(n);
  for (size_t k = 0; k < n; ++k) sorted[k] = cells[order[k]];
  cells.swap(sorted);
}

}  // namespace internal

namespace {

// (key, point index) for every finite point, sorted by key then index.
std::vector<std::pair<uint64_t, uint32_t>> SortedCells(std::span<const Eigen::Vector3f> points,
                                                       float voxel_size) {
  const float inverse_voxel = 1.0f / voxel_size;
  std::vector<std::pair<uint64_t, uint32_t>> cells;
  cells.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    if (Finite(points[i])) cells.emplace_back(CellKey(points[i], inverse_voxel), static_cast<uint32_t>(i));
  }
  internal::SortByKeyThenIndex(cells);
  return cells;
}

// Every pair of points closer than `radius`, once (in either orientation), found with a grid of
// cells `radius` wide: a neighbour lies in one of the 27 cells around a point's own, and with z
// in the low bits of the key the z-cells of one (x, y) column are one contiguous run of the
// sorted keys. Deterministic: pairs follow the sorted cells. `pairs` is cleared and refilled.
struct PointPair {
  uint32_t i = 0, j = 0;
  float squared_distance = 0.0f;
};

uint64_t PackCell(uint64_t x, uint64_t y, uint64_t z) {
  return ((x & kCellMask) << 42) | ((y & kCellMask) << 21) | (z & kCellMask);
}

void PairsWithin(const std::vector<Eigen::Vector3f>& points, float radius,
                 std::vector<std::pair<uint64_t, uint32_t>>& cells, std::vector<PointPair>& pairs) {
  const float inverse = 1.0f / radius;
  const float radius_squared = radius * radius;
  cells.clear();
  for (size_t i = 0; i < points.size(); ++i) {
    cells.emplace_back(CellKey(points[i], inverse), static_cast<uint32_t>(i));
  }
  internal::SortByKeyThenIndex(cells);
  pairs.clear();
  // One cell at a time, against itself and the half of its 26 neighbours that follow it in key
  // order (columns (dx, dy) > (0, 0) lexicographically, and the cell above in its own column):
  // every pair of cells is visited once, so every pair of points is found once.
  std::array<std::pair<size_t, size_t>, 5> ranges;
  for (size_t begin = 0; begin < cells.size();) {
    const uint64_t key = cells[begin].first;
    size_t end = begin + 1;
    while (end < cells.size() && cells[end].first == key) ++end;
    const uint64_t cx = (key >> 42) & kCellMask, cy = (key >> 21) & kCellMask, cz = key & kCellMask;
    auto range = [&](uint64_t low, uint64_t high) {
      const auto first =
          std::lower_bound(cells.begin(), cells.end(), std::make_pair(low, uint32_t{0}));
      const auto last = std::upper_bound(
          first, cells.end(), std::make_pair(high, std::numeric_limits<uint32_t>::max()));
      return std::make_pair(static_cast<size_t>(first - cells.begin()),
                            static_cast<size_t>(last - cells.begin()));
    };
    ranges[0] = range(PackCell(cx, cy, cz + 1), PackCell(cx, cy, cz + 1));
    ranges[1] = range(PackCell(cx, cy + 1, cz - 1), PackCell(cx, cy + 1, cz + 1));
    ranges[2] = range(PackCell(cx + 1, cy - 1, cz - 1), PackCell(cx + 1, cy - 1, cz + 1));
    ranges[3] = range(PackCell(cx + 1, cy, cz - 1), PackCell(cx + 1, cy, cz + 1));
    ranges[4] = range(PackCell(cx + 1, cy + 1, cz - 1), PackCell(cx + 1, cy + 1, cz + 1));
    for (size_t a = begin; a < end; ++a) {
      const uint32_t i = cells[a].second;
      const Eigen::Vector3f p = points[i];
      auto visit = [&](size_t from, size_t to) {
        for (size_t b = from; b < to; ++b) {
          const uint32_t j = cells[b].second;
          const float d = (points[j] - p).squaredNorm();
          if (d <= radius_squared) pairs.push_back({i, j, d});
        }
      };
      visit(a + 1, end);  // the same cell
      for (const auto& [from, to] : ranges) visit(from, to);
    }
    begin = end;
  }
}

// Scratch memory of ComputeFpfh, kept per thread so that the hot path does not fault in fresh
// pages on every call; released when a call needed more than kMaxKeptPairs pairs.
// 33 FPFH bins padded to 36 and aligned, so that the weighting runs on whole SIMD registers.
struct alignas(16) Histogram36 {
  float bins[36] = {};
  Eigen::Map<Eigen::Array<float, 36, 1>, Eigen::Aligned16> Map() {
    return Eigen::Map<Eigen::Array<float, 36, 1>, Eigen::Aligned16>(bins);
  }
  Eigen::Map<const Eigen::Array<float, 36, 1>, Eigen::Aligned16> Map() const {
    return Eigen::Map<const Eigen::Array<float, 36, 1>, Eigen::Aligned16>(bins);
  }
};

struct FpfhScratch {
  std::vector<std::pair<uint64_t, uint32_t>> cells;
  std::vector<PointPair> pairs;
  std::vector<Histogram36> spfh, fpfh;
};
constexpr size_t kMaxKeptPairs = size_t{1} << 20;

// The FPFH bins (11 each) of the pair features of pcl::computePairFeatures: a Darboux frame
// u = n1, v = d x u / |d x u|, w = u x v on the source point (the one whose normal makes the
// smaller angle with the connecting line d), f1 = atan2(w.n2, u.n2) in [-pi, pi], f2 = v.n2 and
// f3 = u.d / |d| in [-1, 1]. Degenerate pairs give (0, 0, 0), which FPFH still counts.
struct PairBins {
  int b1 = 0, b2 = 0, b3 = 0;
};

int Bin11(double normalised) {  // normalised in [0, 1]
  return std::clamp(static_cast<int>(std::floor(11.0 * normalised)), 0, 10);
}

// The bin of atan2(y, x) among 11 equal bins over [-pi, pi], without the atan2: bin k starts at
// theta_k = -pi + 2 pi k / 11, and within a half-plane theta >= theta_k exactly when (x, y) lies
// counter-clockwise of the direction of theta_k. No theta_k is 0 or pi (11 is odd), so each
// half-plane holds five of them. Equals PCL's floor(11 (atan2 + pi) / 2 pi) except within float
// rounding of a bin edge.
int AngleBin11(float y, float x) {
  struct Edge {
    float cos, sin;
  };
  static const std::array<Edge, 10> kEdges = [] {
    std::array<Edge, 10> edges;
    for (int k = 1; k <= 10; ++k) {
      const double theta = -M_PI + 2.0 * M_PI * k / 11.0;
      edges[k - 1] = {static_cast<float>(std::cos(theta)), static_cast<float>(std::sin(theta))};
    }
    return edges;
  }();
  // Upper half-plane (theta in [0, pi]): past all five negative edges, and past each positive
  // one it is counter-clockwise of. Lower half-plane: past the negative edges it is ccw of.
  if (x == 0.0f && y == 0.0f) return 5;  // atan2(0, 0) = 0
  const bool upper = y >= 0.0f;
  int bin = upper ? 5 : 0;
  for (int k = upper ? 5 : 0, end = upper ? 10 : 5; k < end; ++k) {
    if (kEdges[k].cos * y - kEdges[k].sin * x >= 0.0f) ++bin;
  }
  return bin;
}

PairBins PairFeatureBins(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1,
                         const Eigen::Vector3f& p2, const Eigen::Vector3f& n2, bool* tie) {
  PairBins bins;
  Eigen::Vector3f d = p2 - p1;
  const float length = d.norm();
  if (!(length > 0.0f)) {  // f1 = f2 = f3 = 0
    bins.b1 = bins.b2 = bins.b3 = 5;
    return bins;
  }
  const float angle1 = n1.dot(d) / length;
  const float angle2 = n2.dot(d) / length;
  if (tie != nullptr) *tie = std::fabs(angle1) == std::fabs(angle2);
  Eigen::Vector3f u = n1, other = n2;
  float f3 = angle1;
  // acos is decreasing: acos|a1| > acos|a2| <=> |a1| < |a2|.
  if (std::fabs(angle1) < std::fabs(angle2)) {
    u = n2;
    other = n1;
    d = -d;
    f3 = -angle2;
  }
  const Eigen::Vector3f v = d.cross(u);
  const float v_norm = v.norm();
  if (!(v_norm > 0.0f)) {
    bins.b1 = bins.b2 = bins.b3 = 5;
    return bins;
  }
  // With v not normalised, w = u x v is |v| times PCL's w; scaling both arguments of atan2 by
  // |v| keeps the angle.
  const Eigen::Vector3f w = u.cross(v);
  const float f2 = v.dot(other) / v_norm;
  bins.b1 = AngleBin11(w.dot(other), v_norm * u.dot(other));
  bins.b2 = Bin11((f2 + 1.0) * 0.5);
  bins.b3 = Bin11((f3 + 1.0) * 0.5);
  return bins;
}

// OpenCV's 8-bit RGB -> LAB conversion of a list of colours, as one row of pixels.
cv::Mat ToLab(std::span<const std::array<uint8_t, 3>> colors) {
  // cv::Mat does not write through this header: cvtColor reads it into a new matrix.
  cv::Mat rgb(1, static_cast<int>(colors.size()), CV_8UC3,
              const_cast<uint8_t*>(colors.data()->data()));
  cv::Mat lab;
  cv::cvtColor(rgb, lab, cv::COLOR_RGB2Lab);
  return lab;
}

std::vector<float> HistogramOfLab(const cv::Mat& lab, int bins) {
  std::vector<float> histogram(static_cast<size_t>(bins) * bins * bins, 0.0f);
  if (lab.empty()) return histogram;
  const int n = lab.cols;
  const uint8_t* px = lab.ptr<uint8_t>(0);
  std::vector<uint32_t> counts(histogram.size(), 0);
  for (int i = 0; i < n; ++i, px += 3) {
    const int l = px[0] * bins / 256, a = px[1] * bins / 256, b = px[2] * bins / 256;
    ++counts[(static_cast<size_t>(l) * bins + a) * bins + b];
  }
  const float inverse_n = 1.0f / static_cast<float>(n);
  for (size_t i = 0; i < counts.size(); ++i) histogram[i] = static_cast<float>(counts[i]) * inverse_n;
  return histogram;
}

absl::Status CheckPositive(float v, const char* field) {
  if (!(v > 0.0f) || !std::isfinite(v)) {
    return absl::InvalidArgumentError(absl::StrCat(field, " must be a positive number of metres, got ", v));
  }
  return absl::OkStatus();
}

bool SameVoxelSize(float a, float b) { return std::abs(a - b) <= 1e-6f * std::max(a, b); }

Eigen::Vector3f Viewpoint(const Candidate& c) { return c.pose.translation().cast<float>(); }

void Compute(Candidate& c, const FeatureOptions& o, bool only_missing) {
  CandidateFeatures& f = c.features;
  const bool want6 = o.lab_histogram_6 && !(only_missing && !f.lab_histogram_6.empty());
  const bool want10 = o.lab_histogram_10 && !(only_missing && !f.lab_histogram_10.empty());
  if (want6 || want10) {
    cv::Mat lab;
    if (!c.colors.empty()) {
      try {
        lab = ToLab(c.colors);
      } catch (const cv::Exception&) {
        lab.release();  // leaves zero histograms: Θapp then rejects the candidate
      }
    }
    if (want6) f.lab_histogram_6 = HistogramOfLab(lab, 6);
    if (want10) f.lab_histogram_10 = HistogramOfLab(lab, 10);
  }
  if (o.mean_lab && !(only_missing && f.mean_lab_computed)) {
    f.mean_lab = MeanLab(c.colors);
    f.mean_lab_computed = true;
  }

  const bool want_local_fpfh =
      o.fpfh_local && !(only_missing && f.fpfh_1cm.voxel_size != 0.0f &&
                        SameVoxelSize(f.fpfh_1cm.voxel_size, o.local_fpfh.voxel_size));
  const bool want_global_fpfh =
      o.fpfh_global && !(only_missing && f.fpfh_3mm.voxel_size != 0.0f &&
                         SameVoxelSize(f.fpfh_3mm.voxel_size, o.global_fpfh.voxel_size));
  const bool want_geometry = o.geometry && !(only_missing && f.geometry_computed);
  const bool want_occupancy =
      o.occupancy_voxel_size > 0.0f &&
      !(only_missing && f.occupancy.voxel_size != 0.0f &&
        SameVoxelSize(f.occupancy.voxel_size, o.occupancy_voxel_size));
  const bool want_trimmed_box =
      o.trimmed_box_fraction >= 0.0f &&
      !(only_missing && f.trimmed_box_fraction == o.trimmed_box_fraction);
  if (!(want_local_fpfh || want_global_fpfh || want_geometry || want_occupancy || want_trimmed_box)) {
    return;
  }

  std::vector<Eigen::Vector3f> scratch;
  const std::vector<Eigen::Vector3f>& world = WorldPoints(c, scratch);
  if (want_local_fpfh) f.fpfh_1cm = ComputeFpfh(world, Viewpoint(c), o.local_fpfh);
  if (want_global_fpfh) f.fpfh_3mm = ComputeFpfh(world, Viewpoint(c), o.global_fpfh);
  if (want_geometry) ComputeGeometry(world, f, o.box_search_points);
  if (want_occupancy) f.occupancy = ComputeOccupancy(world, o.occupancy_voxel_size);
  if (want_trimmed_box) {
    f.trimmed_box_valid = TrimmedBounds(world, o.trimmed_box_fraction, &f.trimmed_lo, &f.trimmed_hi);
    f.trimmed_box_fraction = o.trimmed_box_fraction;
  }
}

}  // namespace

FpfhOptions FpfhOptions::ForVoxelSize(float voxel_size) {
  return FpfhOptions{voxel_size, 2.0f * voxel_size, 2.5f * voxel_size};
}

absl::Status FpfhOptions::Validate() const {
  if (absl::Status s = CheckPositive(voxel_size, "voxel_size"); !s.ok()) return s;
  if (absl::Status s = CheckPositive(normal_radius, "normal_radius"); !s.ok()) return s;
  if (absl::Status s = CheckPositive(feature_radius, "feature_radius"); !s.ok()) return s;
  if (!(feature_radius > normal_radius)) {
    return absl::InvalidArgumentError(absl::StrCat("feature_radius (", feature_radius,
                                                   ") must be larger than normal_radius (",
                                                   normal_radius, ")"));
  }
  if (max_descriptors < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_descriptors must be >= 0 (0 = all), got ", max_descriptors));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const FpfhOptions& o) {
  j = {{"voxel_size", o.voxel_size}, {"normal_radius", o.normal_radius},
       {"feature_radius", o.feature_radius}, {"max_descriptors", o.max_descriptors}};
}

void from_json(const nlohmann::json& j, FpfhOptions& o) {
  const FpfhOptions d;
  o.voxel_size = j.value("voxel_size", d.voxel_size);
  o.normal_radius = j.value("normal_radius", d.normal_radius);
  o.feature_radius = j.value("feature_radius", d.feature_radius);
  o.max_descriptors = j.value("max_descriptors", d.max_descriptors);
}

FeatureOptions FeatureOptions::Global() {
  FeatureOptions o;
  o.lab_histogram_6 = false;
  o.lab_histogram_10 = true;
  o.fpfh_local = false;
  o.fpfh_global = true;
  o.geometry = true;
  o.occupancy_voxel_size = 0.0f;
  o.mean_lab = true;
  o.box_search_points = 2048;
  return o;
}

absl::Status FeatureOptions::Validate() const {
  if (box_search_points < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "box_search_points must be >= 0 (0 = the principal axes), got ", box_search_points));
  }
  if (!(occupancy_voxel_size >= 0.0f) || !std::isfinite(occupancy_voxel_size)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "occupancy_voxel_size must be >= 0 metres (0 = skip), got ", occupancy_voxel_size));
  }
  if (!(trimmed_box_fraction < 0.25f) || std::isnan(trimmed_box_fraction)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "trimmed_box_fraction must be < 0.25 (negative = skip), got ", trimmed_box_fraction));
  }
  if (absl::Status s = local_fpfh.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("local_fpfh.", std::string(s.message())));
  }
  if (absl::Status s = global_fpfh.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("global_fpfh.", std::string(s.message())));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const FeatureOptions& o) {
  j = {{"lab_histogram_6", o.lab_histogram_6},
       {"lab_histogram_10", o.lab_histogram_10},
       {"fpfh_local", o.fpfh_local},
       {"fpfh_global", o.fpfh_global},
       {"geometry", o.geometry},
       {"box_search_points", o.box_search_points},
       {"occupancy_voxel_size", o.occupancy_voxel_size},
       {"mean_lab", o.mean_lab},
       {"trimmed_box_fraction", o.trimmed_box_fraction},
       {"local_fpfh", o.local_fpfh},
       {"global_fpfh", o.global_fpfh}};
}

void from_json(const nlohmann::json& j, FeatureOptions& o) {
  const FeatureOptions d;
  o.lab_histogram_6 = j.value("lab_histogram_6", d.lab_histogram_6);
  o.lab_histogram_10 = j.value("lab_histogram_10", d.lab_histogram_10);
  o.fpfh_local = j.value("fpfh_local", d.fpfh_local);
  o.fpfh_global = j.value("fpfh_global", d.fpfh_global);
  o.geometry = j.value("geometry", d.geometry);
  o.box_search_points = j.value("box_search_points", d.box_search_points);
  o.occupancy_voxel_size = j.value("occupancy_voxel_size", d.occupancy_voxel_size);
  o.mean_lab = j.value("mean_lab", d.mean_lab);
  o.trimmed_box_fraction = j.value("trimmed_box_fraction", d.trimmed_box_fraction);
  // A partial object overrides only the radii it names.
  o.local_fpfh = d.local_fpfh;
  o.global_fpfh = d.global_fpfh;
  if (j.contains("local_fpfh")) {
    nlohmann::json merged = d.local_fpfh;
    merged.merge_patch(j.at("local_fpfh"));
    o.local_fpfh = merged.get<FpfhOptions>();
  }
  if (j.contains("global_fpfh")) {
    nlohmann::json merged = d.global_fpfh;
    merged.merge_patch(j.at("global_fpfh"));
    o.global_fpfh = merged.get<FpfhOptions>();
  }
}

void ComputeFeatures(Candidate& c, const FeatureOptions& options) { Compute(c, options, false); }
void ComputeMissingFeatures(Candidate& c, const FeatureOptions& options) {
  Compute(c, options, true);
}

const std::vector<Eigen::Vector3f>& WorldPoints(const Candidate& c,
                                                std::vector<Eigen::Vector3f>& scratch) {
  if (!c.points_world.empty() || c.points_camera.empty()) return c.points_world;
  const Eigen::Isometry3f pose = c.pose.cast<float>();
  scratch.clear();
  scratch.reserve(c.points_camera.size());
  for (const auto& p : c.points_camera) scratch.push_back(pose * p);
  return scratch;
}

const std::vector<Eigen::Vector3f>& CameraPoints(const Candidate& c,
                                                 std::vector<Eigen::Vector3f>& scratch) {
  if (!c.points_camera.empty() || c.points_world.empty()) return c.points_camera;
  const Eigen::Isometry3f world_to_camera = c.pose.inverse().cast<float>();
  scratch.clear();
  scratch.reserve(c.points_world.size());
  for (const auto& p : c.points_world) scratch.push_back(world_to_camera * p);
  return scratch;
}

std::vector<float> LabHistogram(std::span<const std::array<uint8_t, 3>> colors, int bins) {
  bins = std::clamp(bins, 1, 64);
  if (colors.empty()) return HistogramOfLab(cv::Mat(), bins);
  try {
    return HistogramOfLab(ToLab(colors), bins);
  } catch (const cv::Exception&) {
    return HistogramOfLab(cv::Mat(), bins);
  }
}

std::vector<Eigen::Vector3f> VoxelCentroids(std::span<const Eigen::Vector3f> points,
                                            float voxel_size) {
  std::vector<Eigen::Vector3f> centroids;
  if (!(voxel_size > 0.0f)) return centroids;
  const auto cells = SortedCells(points, voxel_size);
  for (size_t begin = 0; begin < cells.size();) {
    size_t end = begin;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (end < cells.size() && cells[end].first == cells[begin].first) {
      sum += points[cells[end].second].cast<double>();
      ++end;
    }
    centroids.push_back((sum / static_cast<double>(end - begin)).cast<float>());
    begin = end;
  }
  return centroids;
}

void VoxelColorGrid::Add(std::span<const Eigen::Vector3f> points,
                         std::span<const std::array<uint8_t, 3>> colors, const Eigen::Isometry3f& transform) {
  constexpr std::array<uint8_t, 3> kGrey = {128, 128, 128};
  if (!(voxel_size_ > 0.0f)) return;
  std::vector<Eigen::Vector3f> moved;
  moved.reserve(points.size());
  for (const Eigen::Vector3f& p : points) moved.push_back(transform * p);
  // The batch's own cells, in (key, point index) order so that sums follow the points' order.
  std::vector<Cell> batch;
  for (const auto& [key, i] : SortedCells(moved, voxel_size_)) {
    if (batch.empty() || batch.back().key != key) batch.push_back(Cell{key, Eigen::Vector3d::Zero(), {0, 0, 0}, 0});
    Cell& cell = batch.back();
    cell.sum += moved[i].cast<double>();
    const std::array<uint8_t, 3>& rgb = i < colors.size() ? colors[i] : kGrey;
    for (int c = 0; c < 3; ++c) cell.color_sum[c] += rgb[c];
    ++cell.count;
  }
  // Merge the two ascending runs, combining equal keys (existing points first).
  std::vector<Cell> merged;
  merged.reserve(cells_.size() + batch.size());
  size_t a = 0, b = 0;
  while (a < cells_.size() || b < batch.size()) {
    if (b == batch.size() || (a < cells_.size() && cells_[a].key < batch[b].key)) {
      merged.push_back(cells_[a++]);
    } else if (a == cells_.size() || batch[b].key < cells_[a].key) {
      merged.push_back(batch[b++]);
    } else {
      Cell cell = cells_[a++];
      const Cell& more = batch[b++];
      cell.sum += more.sum;
      for (int c = 0; c < 3; ++c) cell.color_sum[c] += more.color_sum[c];
      cell.count += more.count;
      merged.push_back(cell);
    }
  }
  cells_ = std::move(merged);
}

void VoxelColorGrid::Extract(std::vector<Eigen::Vector3f>& points,
                             std::vector<std::array<uint8_t, 3>>& colors) const {
  points.clear();
  colors.clear();
  points.reserve(cells_.size());
  colors.reserve(cells_.size());
  for (const Cell& cell : cells_) {
    points.push_back((cell.sum / static_cast<double>(cell.count)).cast<float>());
    std::array<uint8_t, 3> rgb;
    for (int c = 0; c < 3; ++c) rgb[c] = static_cast<uint8_t>((cell.color_sum[c] + cell.count / 2) / cell.count);
    colors.push_back(rgb);
  }
}

uint64_t OccupancyKey(const Eigen::Vector3f& p, float voxel_size) { return CellKey(p, 1.0f / voxel_size); }

VoxelOccupancy ComputeOccupancy(std::span<const Eigen::Vector3f> points, float voxel_size) {
  VoxelOccupancy occupancy;
  occupancy.voxel_size = voxel_size;
  if (!(voxel_size > 0.0f)) return occupancy;
  const float inverse_voxel = 1.0f / voxel_size;
  occupancy.keys.reserve(points.size());
  for (const auto& p : points) {
    if (Finite(p)) occupancy.keys.push_back(CellKey(p, inverse_voxel));
  }
  std::sort(occupancy.keys.begin(), occupancy.keys.end());
  occupancy.keys.erase(std::unique(occupancy.keys.begin(), occupancy.keys.end()),
                       occupancy.keys.end());
  return occupancy;
}

size_t CountCommonKeys(std::span<const uint64_t> a, std::span<const uint64_t> b) {
  size_t common = 0;
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (a[i] < b[j]) {
      ++i;
    } else if (b[j] < a[i]) {
      ++j;
    } else {
      ++common;
      ++i;
      ++j;
    }
  }
  return common;
}

size_t CountKeysNear(std::span<const uint64_t> from, std::span<const uint64_t> to, int tolerance) {
  if (tolerance <= 0) return CountCommonKeys(from, to);
  tolerance = std::min(tolerance, 3);
  size_t near = 0;
  for (const uint64_t key : from) {
    const int64_t x = static_cast<int64_t>((key >> 42) & kCellMask);
    const int64_t y = static_cast<int64_t>((key >> 21) & kCellMask);
    const int64_t z = static_cast<int64_t>(key & kCellMask);
    bool found = false;
    for (int64_t dx = -tolerance; dx <= tolerance && !found; ++dx) {
      for (int64_t dy = -tolerance; dy <= tolerance && !found; ++dy) {
        // With z in the low bits, the cells z-t..z+t of one (x, y) column are one key range.
        const uint64_t column = ((static_cast<uint64_t>(x + dx) & kCellMask) << 42) |
                                ((static_cast<uint64_t>(y + dy) & kCellMask) << 21);
        const uint64_t lo = column | (static_cast<uint64_t>(std::max<int64_t>(z - tolerance, 0)) & kCellMask);
        const uint64_t hi = column | (static_cast<uint64_t>(std::min<int64_t>(z + tolerance, kCellMask)) & kCellMask);
        const auto it = std::lower_bound(to.begin(), to.end(), lo);
        found = it != to.end() && *it <= hi;
      }
    }
    near += found;
  }
  return near;
}

double OccupancyOverlap(std::span<const uint64_t> a, std::span<const uint64_t> b, int tolerance) {
  const size_t smaller = std::min(a.size(), b.size());
  if (smaller == 0) return 0.0;
  size_t near = 0;
  if (tolerance <= 0) {
    near = CountCommonKeys(a, b);
  } else if (a.size() != b.size()) {
    near = a.size() < b.size() ? CountKeysNear(a, b, tolerance) : CountKeysNear(b, a, tolerance);
  } else {
    near = std::max(CountKeysNear(a, b, tolerance), CountKeysNear(b, a, tolerance));
  }
  return static_cast<double>(near) / static_cast<double>(smaller);
}

Eigen::Vector3i OccupancyCell(uint64_t key) {
  auto coordinate = [](uint64_t bits) { return static_cast<int>(static_cast<int64_t>(bits & kCellMask) - kCellOffset); };
  return {coordinate(key >> 42), coordinate(key >> 21), coordinate(key)};
}

void ShiftOccupancyKeys(const Eigen::Vector3i& shift, std::vector<uint64_t>& keys) {
  auto pack = [](int64_t c) { return static_cast<uint64_t>(c + kCellOffset) & kCellMask; };
  for (uint64_t& key : keys) {
    const Eigen::Vector3i cell = OccupancyCell(key) + shift;
    key = (pack(cell.x()) << 42) | (pack(cell.y()) << 21) | pack(cell.z());
  }
}

FpfhSet ComputeFpfh(std::span<const Eigen::Vector3f> points, const Eigen::Vector3f& viewpoint,
                    const FpfhOptions& options) {
  FpfhSet result;
  result.voxel_size = options.voxel_size;
  if (!options.Validate().ok()) return result;
  const std::vector<Eigen::Vector3f> centres = VoxelCentroids(points, options.voxel_size);
  if (centres.size() < 3) return result;  // a normal needs three points
  const size_t n = centres.size();
  thread_local FpfhScratch scratch;
  std::vector<PointPair>& pairs = scratch.pairs;
  PairsWithin(centres, options.feature_radius, scratch.cells, pairs);

  // Normals as pcl::NormalEstimation computes them: the least-variance direction of the
  // neighbours within normal_radius (the point included), needing three; flipped to face the
  // viewpoint. Moments are taken about each point itself: d = pj - pi adds d to i's first moment
  // and -d to j's, d d^T to both second moments.
  const float normal_radius_squared = options.normal_radius * options.normal_radius;
  std::vector<Eigen::Vector3d> first(n, Eigen::Vector3d::Zero());
  std::vector<Eigen::Matrix3d> second(n, Eigen::Matrix3d::Zero());
  std::vector<int> normal_count(n, 1);
  for (const PointPair& pair : pairs) {
    if (pair.squared_distance > normal_radius_squared) continue;
    const Eigen::Vector3d d = (centres[pair.j] - centres[pair.i]).cast<double>();
    const Eigen::Matrix3d outer = d * d.transpose();
    first[pair.i] += d;
    first[pair.j] -= d;
    second[pair.i] += outer;
    second[pair.j] += outer;
    ++normal_count[pair.i];
    ++normal_count[pair.j];
  }
  std::vector<Eigen::Vector3f> normals(n, Eigen::Vector3f::Zero());
  std::vector<uint8_t> has_normal(n, 0);
  for (size_t i = 0; i < n; ++i) {
    if (normal_count[i] < 3) continue;
    const Eigen::Vector3d mean = first[i] / normal_count[i];
    const Eigen::Matrix3d covariance = second[i] / normal_count[i] - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
    solver.computeDirect(covariance);
    Eigen::Vector3f normal = solver.eigenvectors().col(0).cast<float>();
    if (!normal.allFinite() || normal.squaredNorm() == 0.0f) continue;
    normal.normalize();
    if ((viewpoint - centres[i]).dot(normal) < 0.0f) normal = -normal;
    normals[i] = normal;
    has_normal[i] = 1;
  }

  // Which centres get a descriptor: those with a normal and a neighbour with a normal at a
  // nonzero distance (its SPFH then makes every sub-histogram positive, below). With at most
  // max_descriptors kept, only the chosen ones (entries k * m / max of those m) and the
  // neighbours whose SPFH they weight are computed: the same floats, in the same order, as
  // computing all and choosing afterwards. A weight 1 / d^2 that overflows (a NaN descriptor,
  // dropped) or is so small that weighting underflows to 0 (radii of kilometres) breaks that
  // foresight: then everything is computed.
  const size_t keep = static_cast<size_t>(options.max_descriptors);
  std::vector<uint8_t> spfh_needed(n, 1), chosen(n, 1);
  if (keep > 0) {
    std::vector<uint8_t> has_partner(n, 0);
    bool overflow = false;
    for (const PointPair& pair : pairs) {
      if (!has_normal[pair.i] || !has_normal[pair.j] || pair.squared_distance == 0.0f) continue;
      has_partner[pair.i] = has_partner[pair.j] = 1;
      const float weight = 1.0f / pair.squared_distance;
      overflow |= !std::isfinite(weight) || weight < 1e-20f;
    }
    std::vector<uint32_t> described;
    for (size_t i = 0; i < n; ++i) {
      if (has_normal[i] && has_partner[i]) described.push_back(static_cast<uint32_t>(i));
    }
    if (!overflow && described.size() > keep) {
      std::fill(chosen.begin(), chosen.end(), 0);
      std::fill(spfh_needed.begin(), spfh_needed.end(), 0);
      for (size_t k = 0; k < keep; ++k) chosen[described[k * described.size() / keep]] = 1;
      for (const PointPair& pair : pairs) {
        if (!has_normal[pair.i] || !has_normal[pair.j] || pair.squared_distance == 0.0f) continue;
        if (chosen[pair.i]) spfh_needed[pair.j] = 1;
        if (chosen[pair.j]) spfh_needed[pair.i] = 1;
      }
    }
  }

  // SPFH: one histogram of pair features per centre over its neighbours with normals, each
  // sub-histogram summing to 100 as in PCL. A voxel without a normal is left out entirely, as
  // if removed from the cloud.
  std::vector<int> pair_count(n, 0);
  for (const PointPair& pair : pairs) {
    if (has_normal[pair.i] && has_normal[pair.j]) {
      ++pair_count[pair.i];
      ++pair_count[pair.j];
    }
  }
  std::vector<Histogram36>& spfh = scratch.spfh;
  std::vector<Histogram36>& fpfh = scratch.fpfh;
  spfh.assign(n, Histogram36{});
  fpfh.assign(n, Histogram36{});
  for (const PointPair& pair : pairs) {
    const uint32_t i = pair.i, j = pair.j;
    if (!has_normal[i] || !has_normal[j] || !(spfh_needed[i] || spfh_needed[j])) continue;
    bool tie = false;
    const PairBins ij = PairFeatureBins(centres[i], normals[i], centres[j], normals[j], &tie);
    // The features do not depend on the order of the pair except on an exact tie of the two
    // angles to the connecting line (PCL keeps the first point as the source then).
    const PairBins ji =
        tie ? PairFeatureBins(centres[j], normals[j], centres[i], normals[i], nullptr) : ij;
    const float increment_i = 100.0f / static_cast<float>(pair_count[i]);
    const float increment_j = 100.0f / static_cast<float>(pair_count[j]);
    spfh[i].bins[ij.b1] += increment_i;
    spfh[i].bins[11 + ij.b2] += increment_i;
    spfh[i].bins[22 + ij.b3] += increment_i;
    spfh[j].bins[ji.b1] += increment_j;
    spfh[j].bins[11 + ji.b2] += increment_j;
    spfh[j].bins[22 + ji.b3] += increment_j;
  }

  // FPFH as pcl::FPFHEstimation weights it: the neighbours' SPFH (the point itself and
  // coincident points excluded) weighted by 1 / squared distance, each of the three
  // sub-histograms renormalised; here to 1/3 each, so that the descriptor sums to 1.
  for (const PointPair& pair : pairs) {
    const uint32_t i = pair.i, j = pair.j;
    if (!has_normal[i] || !has_normal[j] || pair.squared_distance == 0.0f) continue;
    const float weight = 1.0f / pair.squared_distance;
    if (chosen[i]) fpfh[i].Map() += weight * spfh[j].Map();
    if (chosen[j]) fpfh[j].Map() += weight * spfh[i].Map();
  }
  result.centres.reserve(n);
  result.descriptors.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (!has_normal[i] || !chosen[i]) continue;
    std::array<double, 3> part = {0.0, 0.0, 0.0};
    for (int b = 0; b < 33; ++b) part[b / 11] += fpfh[i].bins[b];
    // No neighbour within feature_radius: PCL leaves an all-zero (or NaN) histogram; dropped.
    if (!(part[0] > 0.0 && part[1] > 0.0 && part[2] > 0.0)) continue;
    std::array<float, 33> descriptor;
    for (int b = 0; b < 33; ++b) {
      descriptor[b] = static_cast<float>(fpfh[i].bins[b] / (3.0 * part[b / 11]));
    }
    result.centres.push_back(centres[i]);
    result.descriptors.push_back(descriptor);
  }
  if (pairs.capacity() > kMaxKeptPairs) {
    scratch = FpfhScratch{};  // a large model: give the memory back
  }
  const size_t computed = result.descriptors.size();
  if (keep > 0 && computed > keep) {  // the overflow case above: choose now
    for (size_t k = 0; k < keep; ++k) {  // k * computed / keep >= k: in place, front to back
      const size_t i = k * computed / keep;
      result.centres[k] = result.centres[i];
      result.descriptors[k] = result.descriptors[i];
    }
    result.centres.resize(keep);
    result.descriptors.resize(keep);
    result.centres.shrink_to_fit();
    result.descriptors.shrink_to_fit();
  }
  return result;
}

Eigen::Vector3f MeanLab(std::span<const std::array<uint8_t, 3>> colors) {
  if (colors.empty()) return Eigen::Vector3f::Zero();
  Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
  for (const auto& c : colors) rgb += Eigen::Vector3d(c[0], c[1], c[2]);
  rgb /= static_cast<double>(colors.size());
  cv::Mat pixel(1, 1, CV_8UC3, cv::Scalar(rgb.x(), rgb.y(), rgb.z()));
  cv::Mat lab;
  cv::cvtColor(pixel, lab, cv::COLOR_RGB2Lab);
  const cv::Vec3b v = lab.at<cv::Vec3b>(0, 0);
  return Eigen::Vector3f(v[0], v[1], v[2]);
}

bool TrimmedBounds(std::span<const Eigen::Vector3f> points, float trim, Eigen::Vector3f* lo,
                   Eigen::Vector3f* hi) {
  std::vector<float> values;
  values.reserve(points.size());
  for (int k = 0; k < 3; ++k) {
    values.clear();
    for (const auto& p : points) {
      if (Finite(p)) values.push_back(p[k]);
    }
    const size_t n = values.size();
    if (n < 3) {
      lo->setZero();
      hi->setZero();
      return false;
    }
    const size_t cut = static_cast<size_t>(std::floor(trim * static_cast<float>(n)));
    std::nth_element(values.begin(), values.begin() + cut, values.end());
    (*lo)[k] = values[cut];
    std::nth_element(values.begin(), values.begin() + (n - 1 - cut), values.end());
    (*hi)[k] = values[n - 1 - cut];
  }
  return true;
}

namespace {

// The principal axes turned, one axis at a time, until the sides of the box around the points
// lie along their surfaces. PCA's axes fit the spread, not the sides: a box seen across a corner
// (two faces, an L in plan) spreads most along the diagonal, and its PCA extent is that diagonal
// (a 0.50 x 0.38 m microwave measured 0.60 m, beyond Θsize's reach). Nor does the box of least
// area find the sides: around an L, the box along the diagonal has the same area as the one
// along the faces. The closeness criterion of L-shape fitting does (Zhang et al., "Efficient
// L-Shape Fitting for Vehicle Detection Using Laser Scanners", IV 2017): the turn whose box has
// its points nearest its sides, the sum of 1 / max(d, 5 mm) over the points with d the distance
// to the nearest side. Each axis in turn, the other two are turned by 0, 4, .., 88 degrees,
// then by 1 degree steps within 2 of the best (the first of equals, so PCA's axes stay where
// nothing is better: a cylinder); twice over all three axes. Searched on a sample of at most
// `max_sample` points (every k-th).
Eigen::Matrix3d BoxAxesAlongTheSurface(std::span<const Eigen::Vector3f> points,
                                       const Eigen::Vector3d& mean, Eigen::Matrix3d axes,
                                       size_t max_sample) {
  constexpr int kCoarseDegrees = 4;
  constexpr int kRounds = 2;
  constexpr double kNearSide = 0.005;  // metres
  if (max_sample == 0) return axes;
  std::vector<Eigen::Vector3d> sample;
  const size_t stride = std::max<size_t>(1, points.size() / max_sample);
  for (size_t i = 0; i < points.size(); i += stride) {
    if (Finite(points[i])) sample.push_back(points[i].cast<double>() - mean);
  }
  if (sample.size() < 3) return axes;
  std::vector<Eigen::Vector2d> sample_uv(sample.size()), turned(sample.size());
  // Closeness of the (u, v) coordinates turned by `degrees` to the sides of their rectangle.
  const auto closeness_at = [&](int degrees) {
    const double angle = degrees * std::numbers::pi / 180.0;
    const double c = std::cos(angle), s = std::sin(angle);
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector2d hi = -lo;
    for (size_t i = 0; i < sample_uv.size(); ++i) {
      const Eigen::Vector2d& uv = sample_uv[i];
      turned[i] = {c * uv.x() + s * uv.y(), c * uv.y() - s * uv.x()};
      lo = lo.cwiseMin(turned[i]);
      hi = hi.cwiseMax(turned[i]);
    }
    double sum = 0.0;
    for (const Eigen::Vector2d& t : turned) {
      const double d = std::min({t.x() - lo.x(), hi.x() - t.x(), t.y() - lo.y(), hi.y() - t.y()});
      sum += 1.0 / std::max(d, kNearSide);
    }
    return sum;
  };
  for (int round = 0; round < kRounds; ++round) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d u = axes.col((k + 1) % 3), v = axes.col((k + 2) % 3);
      for (size_t i = 0; i < sample.size(); ++i) sample_uv[i] = {sample[i].dot(u), sample[i].dot(v)};
      int best = 0;
      double best_closeness = closeness_at(0);
      const auto try_turn = [&](int degrees) {
        const double closeness = closeness_at(degrees);
        if (closeness > best_closeness * (1.0 + 1e-9)) best_closeness = closeness, best = degrees;
      };
      for (int degrees = kCoarseDegrees; degrees < 90; degrees += kCoarseDegrees) try_turn(degrees);
      const int coarse = best;
      for (int offset = 1; offset <= kCoarseDegrees / 2; ++offset) {
        try_turn(coarse - offset);
        try_turn(coarse + offset);
      }
      if (best == 0) continue;
      const double angle = best * std::numbers::pi / 180.0;
      const double c = std::cos(angle), s = std::sin(angle);
      axes.col((k + 1) % 3) = c * u + s * v;
      axes.col((k + 2) % 3) = c * v - s * u;
    }
  }
  return axes;
}

}  // namespace

void ComputeGeometry(std::span<const Eigen::Vector3f> points, CandidateFeatures& features,
                     int box_search_points) {
  features.extent.setZero();
  features.shape = ShapeFeatures{};
  features.eigenvalues.setZero();
  features.centroid_world.setZero();
  features.num_points = 0;
  features.bounds_lo.setZero();
  features.bounds_hi.setZero();
  features.geometry_computed = true;

  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Vector3f bounds_lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f bounds_hi = -bounds_lo;
  uint32_t n = 0;
  for (const auto& p : points) {
    if (!Finite(p)) continue;
    sum += p.cast<double>();
    bounds_lo = bounds_lo.cwiseMin(p);
    bounds_hi = bounds_hi.cwiseMax(p);
    ++n;
  }
  features.num_points = n;
  if (n == 0) return;
  features.bounds_lo = bounds_lo;
  features.bounds_hi = bounds_hi;
  const Eigen::Vector3d mean = sum / n;
  features.centroid_world = mean.cast<float>();

  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    if (!Finite(p)) continue;
    const Eigen::Vector3d d = p.cast<double>() - mean;
    covariance.noalias() += d * d.transpose();
  }
  covariance /= n;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
  if (solver.info() != Eigen::Success) return;
  // Eigen sorts ascending; l1 >= l2 >= l3 here. Rounding may leave tiny negatives.
  const Eigen::Vector3d ascending = solver.eigenvalues().cwiseMax(0.0);
  const double l1 = ascending[2], l2 = ascending[1], l3 = ascending[0];
  features.eigenvalues = Eigen::Vector3f(static_cast<float>(l1), static_cast<float>(l2),
                                         static_cast<float>(l3));
  if (l1 > 0.0) {
    features.shape.linearity = static_cast<float>((l1 - l2) / l1);
    features.shape.planarity = static_cast<float>((l2 - l3) / l1);
    features.shape.scatterness = static_cast<float>(l3 / l1);
  }

  const Eigen::Matrix3d axes = BoxAxesAlongTheSurface(points, mean, solver.eigenvectors(),
                                               static_cast<size_t>(std::max(0, box_search_points)));
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d high = -low;
  for (const auto& p : points) {
    if (!Finite(p)) continue;
    const Eigen::Vector3d q = axes.transpose() * (p.cast<double>() - mean);
    low = low.cwiseMin(q);
    high = high.cwiseMax(q);
  }
  std::array<double, 3> extent = {high[0] - low[0], high[1] - low[1], high[2] - low[2]};
  std::sort(extent.begin(), extent.end(), std::greater<>());
  features.extent = Eigen::Vector3f(static_cast<float>(extent[0]), static_cast<float>(extent[1]),
                                    static_cast<float>(extent[2]));
}

double ChiSquaredDistance(std::span<const float> a, std::span<const float> b) {
  if (a.size() != b.size()) return 1.0;
  double sum = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double s = static_cast<double>(a[i]) + b[i];
    if (s > 0.0) {
      const double d = static_cast<double>(a[i]) - b[i];
      sum += d * d / s;
    }
  }
  return 0.5 * sum;
}

const CandidateFeatures& GeometryOf(const Candidate& c, CandidateFeatures& scratch) {
  if (c.features.geometry_computed) return c.features;
  std::vector<Eigen::Vector3f> points;
  ComputeGeometry(WorldPoints(c, points), scratch);
  return scratch;
}

const VoxelOccupancy& OccupancyOf(const Candidate& c, float voxel_size, VoxelOccupancy& scratch) {
  const VoxelOccupancy& cached = c.features.occupancy;
  if (cached.voxel_size != 0.0f && SameVoxelSize(cached.voxel_size, voxel_size)) return cached;
  std::vector<Eigen::Vector3f> points;
  scratch = ComputeOccupancy(WorldPoints(c, points), voxel_size);
  return scratch;
}

const std::vector<float>* CachedLabHistogram(const CandidateFeatures& f, int bins) {
  if (bins == 6 && !f.lab_histogram_6.empty()) return &f.lab_histogram_6;
  if (bins == 10 && !f.lab_histogram_10.empty()) return &f.lab_histogram_10;
  return nullptr;
}

const FpfhSet* CachedFpfh(const CandidateFeatures& f, float voxel_size) {
  if (f.fpfh_1cm.voxel_size != 0.0f && SameVoxelSize(f.fpfh_1cm.voxel_size, voxel_size)) {
    return &f.fpfh_1cm;
  }
  if (f.fpfh_3mm.voxel_size != 0.0f && SameVoxelSize(f.fpfh_3mm.voxel_size, voxel_size)) {
    return &f.fpfh_3mm;
  }
  return nullptr;
}

}  // namespace lrod::discovery
