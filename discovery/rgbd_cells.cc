#include "discovery/rgbd_cells.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <queue>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "absl/strings/str_cat.h"
#include "discovery/candidate_generator.h"

namespace lrod::discovery::internal {
namespace {

constexpr float kMaxDepth = 100.0f;  // metres; anything beyond is garbage, not a reading
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

bool ValidDepth(float z) { return z > 0.0f && z < kMaxDepth; }  // false for NaN

std::string FrameName(const Frame& frame) {
  return frame.source.empty() ? absl::StrCat("frame ", frame.index) : frame.source;
}

// Union-find over cell indices with the component size and, for the colour merging, the
// largest edge weight inside the component (Felzenszwalb-Huttenlocher's Int(C)).
class DisjointSets {
 public:
  explicit DisjointSets(int n) : parent_(n), size_(n, 1), internal_(n, 0.0f) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  int Find(int x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  // Joins the sets of roots a and b; the smaller index stays root, so results do not depend on
  // the order of equal-weight edges beyond their sorted order.
  int Union(int a, int b, float weight) {
    if (a > b) std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
    internal_[a] = std::max({internal_[a], internal_[b], weight});
    return a;
  }
  int Size(int root) const { return size_[root]; }
  float Internal(int root) const { return internal_[root]; }

 private:
  std::vector<int> parent_;
  std::vector<int> size_;
  std::vector<float> internal_;
};

// The fewest cells a segment needs to become a candidate of min_pixels (or a colour region
// to stand as an object's).
int MinObjectCells(const SegmentationOptions& options, int step) {
  return std::max(options.min_region_cells, options.min_pixels / (step * step));
}

// Renumbers `labels` (each in [0, num_labels) or kNoLabel) in raster order of each label's
// first cell; returns how many are left.
int RelabelInRasterOrder(std::vector<int32_t>& labels, int num_labels) {
  std::vector<int32_t> renamed(num_labels, kNoLabel);
  int count = 0;
  for (int32_t& label : labels) {
    if (label < 0) continue;
    if (renamed[label] == kNoLabel) renamed[label] = count++;
    label = renamed[label];
  }
  return count;
}

struct PlaneFit {
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();
  float d = 0.0f;
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  float rms = 0.0f;
  bool ok = false;
};

// Least-squares plane through the cells, normal facing the camera (d > 0). Large sets are
// sampled evenly down to about 4000 cells: as precise a plane, at a fraction of the cost.
PlaneFit FitPlane(const CellGrid& grid, const std::vector<int>& cells) {
  PlaneFit fit;
  if (cells.size() < 3) return fit;
  const size_t stride = std::max<size_t>(1, cells.size() / 4000);
  size_t used = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < cells.size(); k += stride, ++used) mean += grid.points[cells[k]].cast<double>();
  mean /= static_cast<double>(used);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < cells.size(); k += stride) {
    const Eigen::Vector3d q = grid.points[cells[k]].cast<double>() - mean;
    cov += q * q.transpose();
  }
  cov /= static_cast<double>(used);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  if (solver.info() != Eigen::Success) return fit;
  Eigen::Vector3d normal = solver.eigenvectors().col(0);  // smallest eigenvalue first
  double d = -normal.dot(mean);
  if (d < 0.0) {
    normal = -normal;
    d = -d;
  }
  fit.normal = normal.cast<float>();
  fit.d = static_cast<float>(d);
  fit.centroid = mean.cast<float>();
  fit.rms = static_cast<float>(std::sqrt(std::max(0.0, solver.eigenvalues()(0))));
  fit.ok = true;
  return fit;
}

double Cross2(const Eigen::Vector2f& o, const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
  return static_cast<double>(a.x() - o.x()) * (b.y() - o.y()) -
         static_cast<double>(a.y() - o.y()) * (b.x() - o.x());
}

// Andrew's monotone chain: the convex hull, counter-clockwise, without collinear points.
std::vector<Eigen::Vector2f> ConvexHull(std::vector<Eigen::Vector2f> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  std::vector<Eigen::Vector2f> hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && Cross2(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross2(hull[k - 2], hull[k - 1], pts[i - 1]) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

// CIE L*a*b* (D65) of an sRGB colour with channels in [0, 1], through tables built once: the
// same numbers as OpenCV's float conversion to about 0.1, without its one-off table set-up
// (hundreds of ms) or its thread pool.
Eigen::Vector3f SrgbToLab(float r, float g, float b) {
  constexpr int kLinearSize = 4096;
  constexpr int kCbrtSize = 4096;
  constexpr float kCbrtMax = 1.1f;  // X / Xn and Z / Zn stay below 1.09
  struct Tables {
    std::array<float, kLinearSize + 1> linear;
    std::array<float, kCbrtSize + 2> f;
  };
  static const Tables* tables = [] {
    auto* t = new Tables();
    for (int i = 0; i <= kLinearSize; ++i) {
      const double c = static_cast<double>(i) / kLinearSize;
      t->linear[i] = static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
    for (int i = 0; i <= kCbrtSize + 1; ++i) {
      const double x = static_cast<double>(i) * kCbrtMax / kCbrtSize;
      t->f[i] = static_cast<float>(x > 0.008856 ? std::cbrt(x) : 7.787 * x + 16.0 / 116.0);
    }
    return t;
  }();
  auto linear = [&](float c) {
    return tables->linear[static_cast<int>(std::clamp(c, 0.0f, 1.0f) * kLinearSize + 0.5f)];
  };
  auto f = [&](float x) {
    const float pos = std::clamp(x, 0.0f, kCbrtMax) * (kCbrtSize / kCbrtMax);
    const int i = static_cast<int>(pos);
    const float frac = pos - static_cast<float>(i);
    return tables->f[i] + frac * (tables->f[i + 1] - tables->f[i]);
  };
  const float rl = linear(r), gl = linear(g), bl = linear(b);
  const float x = (0.412453f * rl + 0.357580f * gl + 0.180423f * bl) / 0.950456f;
  const float y = 0.212671f * rl + 0.715160f * gl + 0.072169f * bl;
  const float z = (0.019334f * rl + 0.119193f * gl + 0.950227f * bl) / 1.088754f;
  const float fx = f(x), fy = f(y), fz = f(z);
  const float lightness = y > 0.008856f ? 116.0f * fy - 16.0f : 903.3f * y;
  return Eigen::Vector3f(lightness, 500.0f * (fx - fy), 200.0f * (fy - fz));
}

enum class Crease { kSmooth, kConvex, kConcave };

// Above this turn between the normals ClassifyEdge compares, a concave edge is a crease even
// where the surface seems to bend on both sides: the exception is for gentle curves (a bowl of
// 8 cm radius 1.5 m away turns by about 25° there), not for a crease whose normals noise has
// blurred. With 40° and half the share below, large pieces of a bookcase (50 x 40 x 30 cm)
// joined a mug's model in the simulated office (BENCHMARKS.md, session 13).
const float kMaxCurveTurn = static_cast<float>(30.0 * kDegToRad);
// Each side must turn by at least this share of what an even curve gives there.
constexpr float kMinCurveSideShare = 0.75f;

// The crease across the edge between cell i and its 4-neighbour j, judged on the normals one
// cell further out on each side (i - (j - i) and j + (j - i)) where they continue the surface:
// a crease blurs the normals of the cells on it, not of those beside it. Normals facing the
// camera: across a convex edge (na - nb)·(pa - pb) > 0, across a concave one it is negative
// (Stein et al., LCCP). Normals closer than acos(cos_crease) make no crease. Nor does a
// surface that keeps bending the same concave way beyond a and b (a bowl's inside, which turns
// by more than acos(cos_crease) from a to b): a crease has flat sides, so the normals one step
// further out on each side turn by little, while on an even curve each side turns by about
// r / (2r + 1) of the turn between a and b.
Crease ClassifyEdge(const CellGrid& grid, int i, int j, float cos_crease) {
  const int delta = j - i;
  const bool horizontal = delta == 1 || delta == -1;
  const int r = grid.normal_radius;
  auto step_out = [&](int from, int d) {
    const int to = from + r * d;
    if (to < 0 || to >= grid.size()) return from;
    if (horizontal && to / grid.cols != from / grid.cols) return from;
    return grid.Continuous(from, to, r) ? to : from;
  };
  const int a = step_out(i, -delta);
  const int b = step_out(j, delta);
  if (!grid.HasNormal(a) || !grid.HasNormal(b)) return Crease::kSmooth;
  const Eigen::Vector3f& na = grid.normals[a];
  const Eigen::Vector3f& nb = grid.normals[b];
  const float cos_across = na.dot(nb);
  if (cos_across >= cos_crease) return Crease::kSmooth;
  if ((na - nb).dot(grid.points[a] - grid.points[b]) >= 0.0f) return Crease::kConvex;
  // Concave at the edge. Both sides turning on over their next r cells, concave too and by at
  // least kMinCurveSideShare of what an even curve gives (r / (2r + 1) of the turn across), is
  // a curve, not a crease. A side that ends there (the image border, a depth jump) cannot
  // tell: a crease.
  const float turn_across = std::acos(std::clamp(cos_across, -1.0f, 1.0f));
  if (turn_across > kMaxCurveTurn) return Crease::kConcave;
  const float min_side_turn =
      kMinCurveSideShare * turn_across * static_cast<float>(r) / static_cast<float>(2 * r + 1);
  auto bends_on = [&](int near, int d) {
    const int far = step_out(near, d);
    if (far == near || !grid.HasNormal(far)) return false;
    const Eigen::Vector3f& n_near = grid.normals[near];
    const Eigen::Vector3f& n_far = grid.normals[far];
    const bool concave = (n_far - n_near).dot(grid.points[far] - grid.points[near]) < 0.0f;
    return concave && std::acos(std::clamp(n_far.dot(n_near), -1.0f, 1.0f)) >= min_side_turn;
  };
  return bends_on(a, -delta) && bends_on(b, delta) ? Crease::kSmooth : Crease::kConcave;
}

bool IsConcaveEdge(const CellGrid& grid, int i, int j, float cos_concave) {
  return ClassifyEdge(grid, i, j, cos_concave) == Crease::kConcave;
}

}  // namespace

absl::Status ValidateFrameInput(const Frame& frame, const CameraIntrinsics& intrinsics,
                                const FrameContext& context) {
  const std::string name = FrameName(frame);
  if (frame.depth.empty()) return absl::InvalidArgumentError(absl::StrCat(name, ": no depth image"));
  if (frame.depth.type() != CV_32FC1) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": depth must be CV_32FC1 metres, got OpenCV type ", frame.depth.type()));
  }
  if (frame.color.empty()) return absl::InvalidArgumentError(absl::StrCat(name, ": no colour image"));
  if (frame.color.type() != CV_8UC3) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": colour must be CV_8UC3 BGR, got OpenCV type ", frame.color.type()));
  }
  if (frame.color.size() != frame.depth.size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": colour is ", frame.color.cols, "x", frame.color.rows, " but depth is ",
        frame.depth.cols, "x", frame.depth.rows));
  }
  if (intrinsics.width != frame.depth.cols || intrinsics.height != frame.depth.rows) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": images are ", frame.depth.cols, "x", frame.depth.rows, " but the intrinsics are ",
        intrinsics.width, "x", intrinsics.height));
  }
  if (!(intrinsics.fx > 0.0 && intrinsics.fy > 0.0 && std::isfinite(intrinsics.fx) &&
        std::isfinite(intrinsics.fy) && std::isfinite(intrinsics.cx) &&
        std::isfinite(intrinsics.cy))) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": intrinsics need finite fx, fy > 0, got fx=", intrinsics.fx,
                     " fy=", intrinsics.fy));
  }
  if ((context.frame_id >> 52) != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": frame_id ", context.frame_id, " does not fit candidate ids (frame_id << 12)"));
  }
  if (frame.pose.has_value() && !frame.pose->matrix().allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": pose is not finite"));
  }
  return absl::OkStatus();
}

CellGrid BuildCellGrid(const Frame& frame, const CameraIntrinsics& intrinsics,
                       const SegmentationOptions& options) {
  CellGrid grid;
  const int s = options.step;
  grid.step = s;
  grid.width = frame.depth.cols;
  grid.height = frame.depth.rows;
  grid.fx = static_cast<float>(intrinsics.fx);
  grid.fy = static_cast<float>(intrinsics.fy);
  grid.cols = (grid.width + s - 1) / s;
  grid.rows = (grid.height + s - 1) / s;
  grid.depth_noise = static_cast<float>(options.depth_noise);
  grid.depth_step_ratio = static_cast<float>(options.depth_step_ratio);
  const int n = grid.size();
  grid.points.assign(n, Eigen::Vector3f::Zero());
  grid.normals.assign(n, Eigen::Vector3f::Zero());
  grid.pixel_count.assign(n, 0);

  const float fx_inv = static_cast<float>(1.0 / intrinsics.fx);
  const float fy_inv = static_cast<float>(1.0 / intrinsics.fy);
  const float cx = static_cast<float>(intrinsics.cx);
  const float cy = static_cast<float>(intrinsics.cy);
  cv::Mat mean_bgr(grid.rows, grid.cols, CV_32FC3, cv::Scalar(0, 0, 0));
  std::vector<float> x_ray(grid.width);
  for (int x = 0; x < grid.width; ++x) x_ray[x] = (static_cast<float>(x) - cx) * fx_inv;

  // Each cell: the pixels whose depth agrees with a reference pixel (the block centre, else the
  // first pixel with depth), averaged. Averaging lowers depth noise; the agreement test keeps
  // foreground and background apart at occlusion edges.
  for (int r = 0; r < grid.rows; ++r) {
    const int y0 = r * s;
    const int y1 = std::min(y0 + s, grid.height);
    for (int c = 0; c < grid.cols; ++c) {
      const int x0 = c * s;
      const int x1 = std::min(x0 + s, grid.width);
      float z_ref = frame.depth.at<float>(std::min(y0 + s / 2, y1 - 1), std::min(x0 + s / 2, x1 - 1));
      if (!ValidDepth(z_ref)) {
        z_ref = 0.0f;
        for (int y = y0; y < y1 && z_ref == 0.0f; ++y) {
          const float* drow = frame.depth.ptr<float>(y);
          for (int x = x0; x < x1; ++x) {
            if (ValidDepth(drow[x])) {
              z_ref = drow[x];
              break;
            }
          }
        }
        if (z_ref == 0.0f) continue;
      }
      const float tolerance = grid.JumpThreshold(z_ref);
      float sx = 0, sy = 0, sz = 0;
      int sb = 0, sg = 0, sr = 0;
      int count = 0;
      for (int y = y0; y < y1; ++y) {
        const float* drow = frame.depth.ptr<float>(y);
        const cv::Vec3b* crow = frame.color.ptr<cv::Vec3b>(y);
        const float y_ray = (static_cast<float>(y) - cy) * fy_inv;
        for (int x = x0; x < x1; ++x) {
          const float z = drow[x];
          // NaN fails the comparison too.
          if (!(std::abs(z - z_ref) <= tolerance)) continue;
          sx += x_ray[x] * z;
          sy += y_ray * z;
          sz += z;
          sb += crow[x][0];
          sg += crow[x][1];
          sr += crow[x][2];
          ++count;
        }
      }
      const int i = r * grid.cols + c;
      const float inv = 1.0f / static_cast<float>(count);
      grid.points[i] = Eigen::Vector3f(sx * inv, sy * inv, sz * inv);
      grid.pixel_count[i] = static_cast<uint16_t>(count);
      const float to_unit = inv / 255.0f;
      mean_bgr.at<cv::Vec3f>(r, c) = cv::Vec3f(static_cast<float>(sb) * to_unit,
                                               static_cast<float>(sg) * to_unit,
                                               static_cast<float>(sr) * to_unit);
    }
  }
  grid.lab.resize(n);
  for (int r = 0; r < grid.rows; ++r) {
    const cv::Vec3f* row = mean_bgr.ptr<cv::Vec3f>(r);
    for (int c = 0; c < grid.cols; ++c) {
      grid.lab[r * grid.cols + c] = SrgbToLab(row[c][2], row[c][1], row[c][0]);
    }
  }

  // Normals from central differences `radius` cells apart (one-sided at edges and depth jumps),
  // then averaged over the depth-continuous 3x3 neighbourhood.
  grid.normal_radius = std::max(
      1, static_cast<int>(std::lround(static_cast<double>(options.normal_radius_px) / s)));
  const int radius = grid.normal_radius;
  std::vector<Eigen::Vector3f> raw(n, Eigen::Vector3f::Zero());
  auto tangent = [&](int i, int lo, int hi, Eigen::Vector3f& t) {
    const bool lo_ok = lo >= 0 && grid.Continuous(i, lo, radius);
    const bool hi_ok = hi >= 0 && grid.Continuous(i, hi, radius);
    if (lo_ok && hi_ok) {
      t = grid.points[hi] - grid.points[lo];
    } else if (hi_ok) {
      t = grid.points[hi] - grid.points[i];
    } else if (lo_ok) {
      t = grid.points[i] - grid.points[lo];
    } else {
      return false;
    }
    return true;
  };
  for (int r = 0; r < grid.rows; ++r) {
    for (int c = 0; c < grid.cols; ++c) {
      const int i = r * grid.cols + c;
      if (!grid.Valid(i)) continue;
      Eigen::Vector3f tx, ty;
      const int left = c - radius >= 0 ? i - radius : -1;
      const int right = c + radius < grid.cols ? i + radius : -1;
      const int up = r - radius >= 0 ? i - radius * grid.cols : -1;
      const int down = r + radius < grid.rows ? i + radius * grid.cols : -1;
      if (!tangent(i, left, right, tx) || !tangent(i, up, down, ty)) continue;
      Eigen::Vector3f normal = ty.cross(tx);  // image x right, y down: ty x tx faces the camera
      const float norm = normal.norm();
      if (!(norm > 1e-12f)) continue;
      normal /= norm;
      if (normal.dot(grid.points[i]) > 0.0f) normal = -normal;
      raw[i] = normal;
    }
  }
  for (int r = 0; r < grid.rows; ++r) {
    for (int c = 0; c < grid.cols; ++c) {
      const int i = r * grid.cols + c;
      if (raw[i].squaredNorm() < 0.5f) continue;
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (int dr = -1; dr <= 1; ++dr) {
        const int rr = r + dr;
        if (rr < 0 || rr >= grid.rows) continue;
        for (int dc = -1; dc <= 1; ++dc) {
          const int cc = c + dc;
          if (cc < 0 || cc >= grid.cols) continue;
          const int j = rr * grid.cols + cc;
          if (raw[j].squaredNorm() < 0.5f || !grid.Continuous(i, j)) continue;
          sum += raw[j];
        }
      }
      grid.normals[i] = sum.normalized();
    }
  }
  return grid;
}

bool DetectedPlane::InsideHull(const Eigen::Vector3f& p, float margin) const {
  if (hull.size() < 3) return false;
  const Eigen::Vector3f q3 = p - origin;
  const Eigen::Vector2f q(q3.dot(axis_u), q3.dot(axis_v));
  for (size_t i = 0; i < hull.size(); ++i) {
    if (hull_inward_normals[i].dot(q - hull[i]) < -margin) return false;
  }
  return true;
}

namespace {

// The plane (normal, d) with the hull of its inlier cells (in raster order) and their pixels.
DetectedPlane PlaneWithHull(const CellGrid& grid, const std::vector<int>& inliers,
                            const Eigen::Vector3f& normal, float d, const Eigen::Vector3f& origin) {
  DetectedPlane plane;
  plane.plane.normal = normal;
  plane.plane.d = d;
  plane.origin = origin;
  plane.cells = inliers;
  Eigen::Vector3f least = Eigen::Vector3f::UnitX();
  if (std::abs(normal.y()) < std::abs(normal(0)) && std::abs(normal.y()) <= std::abs(normal.z())) {
    least = Eigen::Vector3f::UnitY();
  } else if (std::abs(normal.z()) < std::abs(normal(0))) {
    least = Eigen::Vector3f::UnitZ();
  }
  plane.axis_u = normal.cross(least).normalized();
  plane.axis_v = normal.cross(plane.axis_u);
  // The hull needs only the first and last inlier of each cell row (inliers are in raster
  // order): the camera maps the plane to the image projectively, which keeps hull vertices.
  std::vector<Eigen::Vector2f> projected;
  uint32_t pixels = 0;
  auto project = [&](int c) {
    const Eigen::Vector3f q = grid.points[c] - plane.origin;
    projected.emplace_back(q.dot(plane.axis_u), q.dot(plane.axis_v));
  };
  for (size_t k = 0; k < inliers.size(); ++k) {
    const int c = inliers[k];
    pixels += grid.pixel_count[c];
    const int row = c / grid.cols;
    const bool first = k == 0 || inliers[k - 1] / grid.cols != row;
    const bool last = k + 1 == inliers.size() || inliers[k + 1] / grid.cols != row;
    if (first || last) project(c);
  }
  plane.hull = ConvexHull(std::move(projected));
  double area = 0.0;
  for (size_t i = 0; i < plane.hull.size(); ++i) {
    const Eigen::Vector2f& a = plane.hull[i];
    const Eigen::Vector2f& b = plane.hull[(i + 1) % plane.hull.size()];
    area += static_cast<double>(a.x()) * b.y() - static_cast<double>(b.x()) * a.y();
    const Eigen::Vector2f edge = (b - a).normalized();
    plane.hull_inward_normals.emplace_back(-edge.y(), edge.x());
  }
  plane.area = static_cast<float>(0.5 * area);
  plane.plane.inliers = pixels;
  return plane;
}

// Footprint of a cell at `p` on a surface facing `facing`, m²: step² z² / (fx fy) over the
// cosine of the viewing angle (at least 0.2).
double CellFootprint(const CellGrid& grid, const Eigen::Vector3f& p,
                     const Eigen::Vector3f& facing) {
  const double cell_pixels = static_cast<double>(grid.step) * grid.step;
  const double pixel_area_per_m2 = 1.0 / (static_cast<double>(grid.fx) * grid.fy);
  const float view = std::max(0.2f, std::abs(facing.dot(p.normalized())));
  return cell_pixels * p.z() * p.z() * pixel_area_per_m2 / view;
}

// Among the cells of a region whose normals lie within acos(cos_up) of `up`, those within
// acos(cos_agree) of their most common normal: the normal of up to 256 evenly spaced such cells
// that most of up to 2048 evenly spaced ones agree with (ties: the first).
std::vector<int> DominantNormalCells(const CellGrid& grid, const std::vector<int>& region,
                                     const Eigen::Vector3f& up, float cos_up, float cos_agree) {
  std::vector<int> with_normal;
  for (int c : region) {
    if (grid.HasNormal(c) && grid.normals[c].dot(up) >= cos_up) with_normal.push_back(c);
  }
  if (with_normal.empty()) return {};
  const size_t candidate_stride = std::max<size_t>(1, with_normal.size() / 256);
  const size_t voter_stride = std::max<size_t>(1, with_normal.size() / 2048);
  Eigen::Vector3f best = grid.normals[with_normal.front()];
  size_t best_votes = 0;
  for (size_t k = 0; k < with_normal.size(); k += candidate_stride) {
    const Eigen::Vector3f& n = grid.normals[with_normal[k]];
    size_t votes = 0;
    for (size_t v = 0; v < with_normal.size(); v += voter_stride) {
      votes += grid.normals[with_normal[v]].dot(n) >= cos_agree;
    }
    if (votes > best_votes) {
      best_votes = votes;
      best = n;
    }
  }
  std::vector<int> agreeing;
  for (int c : with_normal) {
    if (grid.normals[c].dot(best) >= cos_agree) agreeing.push_back(c);
  }
  return agreeing;
}

}  // namespace

std::optional<LayerSplit> SplitParallelLayers(const CellGrid& grid, const std::vector<int>& cells,
                                              const Eigen::Vector3f& normal, float d,
                                              int min_cells) {
  constexpr double kMinGap = 0.008;  // metres: a board is 1.5 cm thick, a poster no layer
  constexpr double kMinGapPerSpread = 3.0;
  constexpr double kBin = 0.002;     // metres
  constexpr int kMaxBins = 256;
  constexpr double kMaxValleyPerPeak = 0.5;
  const size_t n = cells.size();
  if (min_cells < 1 || n < 2 * static_cast<size_t>(min_cells)) return std::nullopt;
  std::vector<std::pair<double, int>> by_height(n);
  for (size_t k = 0; k < n; ++k) {
    by_height[k] = {static_cast<double>(normal.dot(grid.points[cells[k]]) + d), cells[k]};
  }
  std::sort(by_height.begin(), by_height.end());
  std::vector<double> sum(n + 1, 0.0), sum2(n + 1, 0.0);
  for (size_t k = 0; k < n; ++k) {
    sum[k + 1] = sum[k] + by_height[k].first;
    sum2[k + 1] = sum2[k] + by_height[k].first * by_height[k].first;
  }
  // 1. The two classes: Otsu's split, which maximises w0 w1 (mean1 - mean0)².
  size_t split = 0;
  double best = -1.0;
  for (size_t k = static_cast<size_t>(min_cells); k + min_cells <= n; ++k) {
    const double m0 = sum[k] / k, m1 = (sum[n] - sum[k]) / (n - k);
    const double between = static_cast<double>(k) * (n - k) * (m1 - m0) * (m1 - m0);
    if (between > best) {
      best = between;
      split = k;
    }
  }
  if (split == 0) return std::nullopt;
  auto spread = [&](size_t begin, size_t end) {
    const double count = static_cast<double>(end - begin);
    const double mean = (sum[end] - sum[begin]) / count;
    return std::sqrt(std::max(0.0, (sum2[end] - sum2[begin]) / count - mean * mean));
  };
  const double gap = (sum[n] - sum[split]) / (n - split) - sum[split] / split;
  if (gap < kMinGap || gap < kMinGapPerSpread * std::max(spread(0, split), spread(split, n))) {
    return std::nullopt;
  }
  // 2. Two layers leave a valley between their peaks: a smoothed histogram of 2 mm bins falls
  //    between the highest bin of either class to half the lower of the two (one noisy plane,
  //    or a plane fitted with a tilt, whose residuals spread evenly, has none). The layers
  //    part at the valley's lowest bin (the first of equals).
  const double lowest = by_height.front().first;
  auto bin_of = [&](double h) {
    return std::min(kMaxBins - 1, static_cast<int>((h - lowest) / kBin));
  };
  std::vector<double> counts(kMaxBins, 0.0);
  for (const auto& [h, cell] : by_height) counts[bin_of(h)] += 1.0;
  std::vector<double> hist(kMaxBins, 0.0);
  for (int b = 0; b < kMaxBins; ++b) {
    hist[b] = 0.5 * counts[b] + 0.25 * ((b > 0 ? counts[b - 1] : 0.0) +
                                        (b + 1 < kMaxBins ? counts[b + 1] : 0.0));
  }
  // A class's peak is its highest local maximum: the slope down from the other class's peak
  // that reaches across the split is none.
  const int split_bin = bin_of(by_height[split].first);
  auto peak_within = [&](int begin, int end) {
    int peak = -1;
    for (int b = begin; b < end; ++b) {
      const bool local_max = (b == 0 || hist[b] >= hist[b - 1]) &&
                             (b + 1 == kMaxBins || hist[b] >= hist[b + 1]);
      if (local_max && hist[b] > 0.0 && (peak < 0 || hist[b] > hist[peak])) peak = b;
    }
    return peak;
  };
  const int back_peak = peak_within(0, split_bin + 1);
  const int front_peak = peak_within(split_bin, kMaxBins);
  if (back_peak < 0 || front_peak <= back_peak) return std::nullopt;
  const int valley = static_cast<int>(
      std::min_element(hist.begin() + back_peak, hist.begin() + front_peak + 1) - hist.begin());
  if (hist[valley] > kMaxValleyPerPeak * std::min(hist[back_peak], hist[front_peak])) {
    return std::nullopt;
  }
  LayerSplit result;
  for (const auto& [h, cell] : by_height) {
    if (bin_of(h) <= valley) {
      result.back.push_back(cell);
    } else {
      result.front.push_back(cell);
    }
  }
  // Where the layers part: halfway between the highest back cell and the lowest front one.
  if (result.front.empty() || result.back.empty()) return std::nullopt;
  result.split_height =
      0.5 * (by_height[result.back.size() - 1].first + by_height[result.back.size()].first);
  std::sort(result.front.begin(), result.front.end());
  std::sort(result.back.begin(), result.back.end());
  return result;
}

std::vector<int> FrontLayer(const CellGrid& grid, const std::vector<int>& cells,
                            const Eigen::Vector3f& normal, float d, int min_cells,
                            double min_area) {
  std::optional<LayerSplit> layers = SplitParallelLayers(grid, cells, normal, d, min_cells);
  if (!layers.has_value()) return {};
  // 3. Each layer large enough for a plane.
  double front_area = 0.0;
  for (int cell : layers->front) front_area += CellFootprint(grid, grid.points[cell], normal);
  const size_t min_count = static_cast<size_t>(min_cells);
  if (layers->back.size() < min_count || layers->front.size() < min_count ||
      front_area < min_area) {
    return {};
  }
  return std::move(layers->front);
}

std::vector<DetectedPlane> DetectSupportPlanes(const CellGrid& grid,
                                               const PlaneSearchOptions& options,
                                               const Eigen::Vector3f& known_up) {
  const int n = grid.size();
  const float tol_abs = static_cast<float>(options.inlier_distance);
  const float tol_m2 = static_cast<float>(options.inlier_distance_per_m2);
  const float tol_front_m2 = static_cast<float>(options.vertical_front_distance_per_m2);
  const float cos_smooth = static_cast<float>(std::cos(options.smooth_angle_deg * kDegToRad));
  // Inliers may deviate more in normal than neighbours do from each other.
  const float cos_inlier = static_cast<float>(std::cos(std::min(
      90.0, std::max(25.0, 3.0 * options.smooth_angle_deg)) * kDegToRad));
  // Cells on one side of a crease agree in normal within twice the smoothness angle.
  const float cos_seed = static_cast<float>(std::cos(2.0 * options.smooth_angle_deg * kDegToRad));
  // Up as known before any plane is found: the given one, else the camera's hint and its tilt.
  const bool up_known = known_up.squaredNorm() >= 0.5f;
  const Eigen::Vector3f up_guess =
      up_known ? known_up
               : Eigen::Vector3d(options.camera_up_hint[0], options.camera_up_hint[1],
                                 options.camera_up_hint[2])
                     .normalized()
                     .cast<float>();
  const float cos_up_guess = static_cast<float>(std::cos(
      (up_known ? options.orientation_tolerance_deg : options.max_camera_tilt_deg) * kDegToRad));

  // 1. Smooth regions: neighbours with nearly equal normals, each on the other's tangent plane.
  DisjointSets sets(n);
  for (int r = 0; r < grid.rows; ++r) {
    for (int c = 0; c < grid.cols; ++c) {
      const int i = r * grid.cols + c;
      if (!grid.HasNormal(i)) continue;
      const float tol = PlaneTolerance(tol_abs, tol_m2, grid.points[i].z());
      for (int j : {c + 1 < grid.cols ? i + 1 : -1, r + 1 < grid.rows ? i + grid.cols : -1}) {
        if (j < 0 || !grid.HasNormal(j) || !grid.Continuous(i, j)) continue;
        if (grid.normals[i].dot(grid.normals[j]) < cos_smooth) continue;
        const Eigen::Vector3f step = grid.points[j] - grid.points[i];
        if (std::abs(grid.normals[i].dot(step)) > tol || std::abs(grid.normals[j].dot(step)) > tol) {
          continue;
        }
        const int a = sets.Find(i);
        const int b = sets.Find(j);
        if (a != b) sets.Union(a, b, 0.0f);
      }
    }
  }
  std::vector<std::vector<int>> regions;
  {
    std::vector<int> region_of(n, -1);
    for (int i = 0; i < n; ++i) {
      if (!grid.HasNormal(i)) continue;
      const int root = sets.Find(i);
      if (sets.Size(root) < options.min_plane_cells) continue;
      if (region_of[root] < 0) {
        region_of[root] = static_cast<int>(regions.size());
        regions.emplace_back();
      }
      regions[region_of[root]].push_back(i);
    }
  }
  std::stable_sort(regions.begin(), regions.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });

  // 2. Fit each large region, gather every cell on its plane, refit, keep the large ones.
  std::vector<uint8_t> claimed(n, 0);
  std::vector<DetectedPlane> planes;
  // A smooth region can bend round a concave crease, through the blended normals along it (a
  // counter top into the wall behind): no plane fits it, and the band below may keep both
  // sides and then lose both. Such a bent region is tried instead from the cells that share its
  // most common up-facing normal: the horizontal supports are what the candidates need. One
  // with no up-facing cells (a shelf's back bending into its sides) is tried from its most
  // common normal of any direction.
  std::vector<uint8_t> in_seed(n, 0);
  // Tries one region: from its plane, or when bent from its dominant up-facing normal.
  // Returns what is left of a bent region for another try.
  auto try_region = [&](const std::vector<int>& region) {
    int already = 0;
    double approx_area = 0.0;
    for (int c : region) {
      already += claimed[c];
      // Used only to skip regions far too small before the full sweep.
      approx_area += CellFootprint(grid, grid.points[c], grid.normals[c]);
    }
    if (2 * already > static_cast<int>(region.size())) return std::vector<int>{};
    if (approx_area < 0.5 * options.min_plane_area) return std::vector<int>{};
    PlaneFit fit = FitPlane(grid, region);
    const bool bent = fit.ok && fit.rms > PlaneTolerance(tol_abs, tol_m2, fit.centroid.z());
    std::vector<int> seed;
    if (bent) {
      seed = DominantNormalCells(grid, region, up_guess, cos_up_guess, cos_seed);
      // No floor or table in it: the walls of a corner (a shelf's back and sides) are
      // supports too, so try its most common normal of any direction.
      if (static_cast<int>(seed.size()) < options.min_plane_cells) {
        seed = DominantNormalCells(grid, region, up_guess, -2.0f, cos_seed);
      }
      if (static_cast<int>(seed.size()) < options.min_plane_cells) return std::vector<int>{};
      fit = FitPlane(grid, seed);
    }
    if (!fit.ok) return std::vector<int>{};
    auto rest_of_region = [&]() {
      std::vector<int> rest;
      if (!bent) return rest;
      for (int c : seed) in_seed[c] = 1;
      for (int c : region) {
        if (!claimed[c] && !in_seed[c]) rest.push_back(c);
      }
      for (int c : seed) in_seed[c] = 0;
      return rest;
    };
    // Smooth regions can creep over rounded edges onto objects: trim the region to a band
    // around its plane that shrinks with the fit's residual, then refit.
    const size_t fitted = bent ? seed.size() : region.size();
    std::vector<int> core;
    float band = 2.0f * fit.rms;
    size_t fit_cells = fitted;
    for (int iteration = 0; iteration < 4 && fit.ok; ++iteration) {
      core.clear();
      for (int c : region) {
        const Eigen::Vector3f& p = grid.points[c];
        const float h = std::abs(fit.normal.dot(p) + fit.d);
        if (h <= std::max(band, PlaneTolerance(tol_abs, tol_m2, p.z()))) core.push_back(c);
      }
      if (static_cast<int>(core.size()) < options.min_plane_cells) break;
      const size_t previous = fit_cells;
      fit_cells = core.size();
      fit = FitPlane(grid, core);
      band = 2.0f * fit.rms;
      if (fit_cells == previous) break;  // converged
    }
    // A curved surface (a bowl, a large cylinder) has no plane through most of its cells.
    if (!fit.ok || 5 * core.size() < 2 * fitted) return rest_of_region();
    // A plane that cannot be horizontal (its normal further from up than a horizontal one's
    // may be) takes what lies in front of it only within the front tolerance: a board in
    // front of its wall, and the flat things on the board, stay out of the wall's fit.
    auto maybe_vertical = [&]() { return std::abs(fit.normal.dot(up_guess)) < cos_up_guess; };
    // From about 1.5 m on a pin board and its wall (1.5 cm behind it) are within the tolerance
    // of one smooth region, and its fit lies between them: the board then stands out of it and
    // joins whatever hangs on it. Keep the back layer; the front one is tried on its own.
    std::vector<int> front_layer;
    if (maybe_vertical()) {
      front_layer = FrontLayer(grid, core, fit.normal, fit.d, options.min_plane_cells,
                               options.min_plane_area);
      if (!front_layer.empty()) {
        for (int c : front_layer) in_seed[c] = 1;
        std::vector<int> back;
        for (int c : core) {
          if (!in_seed[c]) back.push_back(c);
        }
        for (int c : front_layer) in_seed[c] = 0;
        fit = FitPlane(grid, back);
        if (!fit.ok) return front_layer;
      }
    }
    // What to try next: the rest of a bent region, and a front layer the plane did not take.
    auto rest_and_front = [&]() {
      std::vector<int> rest = rest_of_region();
      for (int c : front_layer) {
        if (!claimed[c]) rest.push_back(c);
      }
      std::sort(rest.begin(), rest.end());
      rest.erase(std::unique(rest.begin(), rest.end()), rest.end());
      return rest;
    };
    std::vector<int> inliers;
    for (int iteration = 0; iteration < 2; ++iteration) {
      inliers.clear();
      const bool vertical_fit = maybe_vertical();
      for (int c = 0; c < n; ++c) {
        if (claimed[c] || !grid.Valid(c)) continue;
        const Eigen::Vector3f& p = grid.points[c];
        const float h = fit.normal.dot(p) + fit.d;
        if ((vertical_fit && h > 0.0f) ? h >= PlaneTolerance(tol_abs, tol_front_m2, p.z())
                                       : std::abs(h) > PlaneTolerance(tol_abs, tol_m2, p.z())) {
          continue;
        }
        if (grid.HasNormal(c) && grid.normals[c].dot(fit.normal) < cos_inlier) continue;
        inliers.push_back(c);
      }
      if (static_cast<int>(inliers.size()) < options.min_plane_cells) break;
      PlaneFit refit = FitPlane(grid, inliers);
      if (!refit.ok) break;
      fit = refit;
    }
    if (static_cast<int>(inliers.size()) < options.min_plane_cells) return rest_and_front();

    DetectedPlane plane = PlaneWithHull(grid, inliers, fit.normal, fit.d, fit.centroid);
    if (plane.hull.size() < 3 || plane.area < options.min_plane_area) return rest_and_front();
    for (int c : inliers) claimed[c] = 1;
    planes.push_back(std::move(plane));
    return rest_and_front();
  };
  // A bent region holds a few surfaces at most: what is left after its first try is tried
  // again as a region of its own, bent or not.
  constexpr int kTriesPerRegion = 3;
  for (const std::vector<int>& region : regions) {
    std::vector<int> rest = region;
    for (int tries = 0; tries < kTriesPerRegion &&
                        static_cast<int>(rest.size()) >= options.min_plane_cells;
         ++tries) {
      rest = try_region(rest);
    }
  }
  std::stable_sort(planes.begin(), planes.end(), [](const DetectedPlane& a, const DetectedPlane& b) {
    return a.plane.inliers > b.plane.inliers;
  });

  // 3. Up, then keep the horizontal (normal up) and vertical planes.
  Eigen::Vector3f up = known_up;
  if (up.squaredNorm() < 0.5f) {
    const Eigen::Vector3f hint = Eigen::Vector3d(options.camera_up_hint[0], options.camera_up_hint[1],
                                                 options.camera_up_hint[2])
                                     .normalized()
                                     .cast<float>();
    up = hint;
    const float cos_tilt = static_cast<float>(std::cos(options.max_camera_tilt_deg * kDegToRad));
    for (const DetectedPlane& p : planes) {
      if (p.plane.normal.dot(hint) >= cos_tilt) {
        up = p.plane.normal;
        break;
      }
    }
  }
  const float cos_tol = static_cast<float>(std::cos(options.orientation_tolerance_deg * kDegToRad));
  const float sin_tol = static_cast<float>(std::sin(options.orientation_tolerance_deg * kDegToRad));
  std::vector<DetectedPlane> supports;
  for (DetectedPlane& p : planes) {
    const float along_up = p.plane.normal.dot(up);
    if (along_up >= cos_tol) {
      p.plane.vertical = false;
    } else if (options.find_vertical && std::abs(along_up) <= sin_tol) {
      p.plane.vertical = true;
    } else {
      continue;
    }
    supports.push_back(std::move(p));
  }

  // 4. A horizontal support seen at a grazing angle (a counter top across the room): depth
  //    changes too fast between its cells for a smooth region, so it is found by height along
  //    up among the cells below the camera that no plane took and whose rays lie within
  //    grazing_angle_deg of the horizontal: the fullest 1 cm height bin, refined to the mean
  //    height about it, with every such cell within the plane tolerance of that height. One
  //    plane: a second bin was mostly a slice through the objects standing on the first.
  if (options.grazing_angle_deg > 0.0) {
    const float sin_grazing = static_cast<float>(std::sin(options.grazing_angle_deg * kDegToRad));
    constexpr float kBin = 0.01f;
    const float kCosSide = static_cast<float>(std::cos(60.0 * kDegToRad));
    std::vector<int> pool;
    std::vector<float> height;  // up · p of each pool cell (negative: below the camera)
    std::map<int, int> bins;
    for (int c = 0; c < n; ++c) {
      if (claimed[c] || !grid.Valid(c)) continue;
      const Eigen::Vector3f& p = grid.points[c];
      const float h = up.dot(p);
      if (!(h < 0.0f) || std::abs(up.dot(p.normalized())) > sin_grazing) continue;
      // A cell whose normal is far from up is a side of something, not a table (at a grazing
      // angle a table's cells mostly have no normal, or a noisy one).
      if (grid.HasNormal(c) && grid.normals[c].dot(up) < kCosSide) continue;
      pool.push_back(c);
      height.push_back(h);
      ++bins[static_cast<int>(std::floor(h / kBin))];
    }
    int fullest = 0, fullest_count = 0;
    for (const auto& [bin, count] : bins) {
      if (count > fullest_count) {
        fullest = bin;
        fullest_count = count;
      }
    }
    if (2 * fullest_count >= options.min_plane_cells) {
      const float centre = (static_cast<float>(fullest) + 0.5f) * kBin;
      double sum = 0.0;
      int near = 0;
      for (float h : height) {
        if (std::abs(h - centre) <= 1.5f * kBin) {
          sum += h;
          ++near;
        }
      }
      const float level = static_cast<float>(sum / near);
      std::vector<int> inliers;
      Eigen::Vector3d origin = Eigen::Vector3d::Zero();
      for (size_t k = 0; k < pool.size(); ++k) {
        const Eigen::Vector3f& p = grid.points[pool[k]];
        if (std::abs(height[k] - level) > PlaneTolerance(tol_abs, tol_m2, p.z())) continue;
        inliers.push_back(pool[k]);
        origin += p.cast<double>();
      }
      if (static_cast<int>(inliers.size()) >= options.min_plane_cells) {
        DetectedPlane plane = PlaneWithHull(grid, inliers, up, -level,
                                            (origin / static_cast<double>(inliers.size())).cast<float>());
        if (plane.hull.size() >= 3 && plane.area >= options.min_plane_area) {
          plane.plane.vertical = false;
          supports.push_back(std::move(plane));
        }
      }
    }
  }
  return supports;
}

void DropFacesOfObjects(const CellGrid& grid, std::vector<DetectedPlane>& planes, float min_spacing,
                        float max_height, float slack) {
  if (min_spacing <= 0.0f) return;
  // A monitor stands well inside its desk's hull; a wall meets a counter at the hull's edge.
  constexpr float kFaceInset = 0.05f;
  constexpr size_t kStrayShare = 20;  // at most 1 in 20 cells of a face lie outside the band
  auto face_of_object_on = [&](const DetectedPlane& face, const DetectedPlane& support) {
    if (support.plane.vertical || support.area <= face.area) return false;
    if (!face.plane.vertical) {
      const float h = support.plane.HeightOf(face.origin);
      return h > slack && h < min_spacing && support.InsideHull(face.origin, 0.0f);
    }
    if (!support.InsideHull(face.origin, -kFaceInset)) return false;
    // The sweep that gathered the face's cells may add a few strays elsewhere on its plane.
    size_t outside = 0;
    for (int c : face.cells) {
      const float h = support.plane.HeightOf(grid.points[c]);
      outside += h < -slack || h > max_height;
    }
    return outside * kStrayShare <= face.cells.size();
  };
  std::vector<uint8_t> drop(planes.size(), 0);
  for (size_t f = 0; f < planes.size(); ++f) {
    for (size_t s = 0; s < planes.size() && !drop[f]; ++s) {
      drop[f] = s != f && !drop[s] && face_of_object_on(planes[f], planes[s]);
    }
  }
  std::vector<DetectedPlane> kept;
  for (size_t k = 0; k < planes.size(); ++k) {
    if (!drop[k]) kept.push_back(std::move(planes[k]));
  }
  planes = std::move(kept);
}

int JoinContainerInsides(const CellGrid& grid, const Eigen::Vector3f& up, std::vector<int32_t>& labels,
                         int segments) {
  if (segments < 2 || up.squaredNorm() < 0.5f) return segments;
  struct Extent {
    float low = std::numeric_limits<float>::infinity();
    float high = -std::numeric_limits<float>::infinity();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int cells = 0;
  };
  std::vector<Extent> extent(segments);
  const int n = grid.size();
  for (int c = 0; c < n; ++c) {
    if (labels[c] < 0) continue;
    Extent& e = extent[labels[c]];
    const float h = up.dot(grid.points[c]);
    e.low = std::min(e.low, h);
    e.high = std::max(e.high, h);
    e.sum += grid.points[c].cast<double>();
    ++e.cells;
  }
  // Horizontal: the component of a point across up.
  auto horizontal = [&](const Eigen::Vector3f& p) -> Eigen::Vector3f { return p - up.dot(p) * up; };
  std::vector<Eigen::Vector3f> centre(segments);
  std::vector<float> width(segments, 0.0f);
  for (int k = 0; k < segments; ++k) {
    if (extent[k].cells > 0) centre[k] = horizontal((extent[k].sum / extent[k].cells).cast<float>());
  }
  for (int c = 0; c < n; ++c) {
    if (labels[c] < 0) continue;
    const int k = labels[c];
    width[k] = std::max(width[k], 2.0f * (horizontal(grid.points[c]) - centre[k]).norm());
  }
  // The inside of an open container is concave: its cells' normals turn toward its middle. (On a
  // sphere's inside every point p's does, by at least |g - p| / 2r toward any point g inside.)
  constexpr float kTowardMiddle = 0.1f;   // cosine
  constexpr float kNearMiddle = 0.01f;    // metres: cells this close to the centroid tell nothing
  std::vector<Eigen::Vector3f> middle(segments, Eigen::Vector3f::Zero());
  for (int k = 0; k < segments; ++k) {
    if (extent[k].cells > 0) middle[k] = (extent[k].sum / extent[k].cells).cast<float>();
  }
  std::vector<int> toward(segments, 0), judged(segments, 0);
  for (int c = 0; c < n; ++c) {
    if (labels[c] < 0 || !grid.HasNormal(c)) continue;
    const int k = labels[c];
    const Eigen::Vector3f to_middle = middle[k] - grid.points[c];
    const float distance = to_middle.norm();
    if (distance < kNearMiddle) continue;
    ++judged[k];
    toward[k] += grid.normals[c].dot(to_middle) > kTowardMiddle * distance ? 1 : 0;
  }
  // Shared edges of each pair (a, b): how many, and on how many b lies beyond a across a jump.
  std::map<std::pair<int, int>, std::pair<int, int>> edges;
  for (int r = 0; r < grid.rows; ++r) {
    for (int col = 0; col < grid.cols; ++col) {
      const int i = r * grid.cols + col;
      if (labels[i] < 0) continue;
      for (int j : {col + 1 < grid.cols ? i + 1 : -1, r + 1 < grid.rows ? i + grid.cols : -1}) {
        if (j < 0 || labels[j] < 0 || labels[j] == labels[i]) continue;
        const float zi = grid.points[i].z(), zj = grid.points[j].z();
        const bool jump = std::abs(zi - zj) >= grid.JumpThreshold(std::min(zi, zj));
        const int near = zi < zj ? labels[i] : labels[j];
        const int far = zi < zj ? labels[j] : labels[i];
        auto& e = edges[{near, far}];
        ++e.first;
        e.second += jump ? 1 : 0;
        auto& back = edges[{far, near}];
        ++back.first;
      }
    }
  }
  auto concave = [&](int k) { return judged[k] >= 8 && 5 * toward[k] >= 4 * judged[k]; };
  DisjointSets sets(segments);
  for (const auto& [pair, count] : edges) {
    const auto [a, b] = pair;  // b beyond a
    const auto& [shared, beyond] = count;
    if (shared < 3) continue;
    const Extent& ea = extent[a];
    const Extent& eb = extent[b];
    // Pieces of one concave surface, cut by colour or at a crease (a bowl's inner floor): they
    // meet without a jump either way, and each is concave. Flat faces meeting in a corner are not.
    const bool one_inside = beyond == 0 && edges.at({b, a}).second == 0 && concave(a) && concave(b);
    // The inside beyond the near rim: it stops short of the support, or it is concave (a bowl
    // whose outer wall curves away underneath, its inside reaching as low as its foot).
    const bool inside_beyond_wall = 2 * beyond >= shared && std::abs(ea.high - eb.high) <= 0.02f &&
                                    (eb.low >= ea.low + 0.015f || concave(b)) &&
                                    (centre[b] - centre[a]).norm() <= width[a];
    if (!one_inside && !inside_beyond_wall) continue;
    const int ra = sets.Find(a), rb = sets.Find(b);
    if (ra != rb) sets.Union(ra, rb, 0.0f);
  }
  for (int c = 0; c < n; ++c) {
    if (labels[c] >= 0) labels[c] = sets.Find(labels[c]);
  }
  return RelabelInRasterOrder(labels, segments);
}

int SplitStackedLayers(const CellGrid& grid, const SegmentationOptions& options,
                       const std::vector<int>& plane_of, const std::vector<DetectedPlane>& planes,
                       std::vector<int32_t>& labels, int segments, std::vector<int32_t>& stacked) {
  constexpr float kMaxNormalAngleDeg = 20.0f;  // a cell facing the way of the layers
  constexpr double kMinFacingShare = 0.7;      // of the cells with a normal
  constexpr double kMaxEnclosedShare = 0.6;    // of the back's outline bordering the front
  // Mean colours (weighted L*a*b*) of two layers of one material differ by under 1 (a
  // monitor's neck on its back panel, 1.3 cm proud); a notepad on cork by 17.
  constexpr float kMinColorDistance = 5.0f;
  // A back piece bordering a plane parallel to it along this share of its outline (the edges
  // to the front aside) is more of that support: a pin board whose cells the wall's fit took
  // in part.
  constexpr double kMinSupportBorder = 0.2;
  constexpr int kMaxSplitsPerSegment = 3;  // tries per segment, on average
  const int n = grid.size();
  stacked.assign(n, -1);
  const int min_cells = MinObjectCells(options, grid.step);
  if (segments == 0) return segments;
  const float lightness = static_cast<float>(options.lightness_weight);
  const int cols = grid.cols;
  const float cos_facing = static_cast<float>(std::cos(kMaxNormalAngleDeg * kDegToRad));
  std::vector<std::vector<int>> members(segments);
  for (int c = 0; c < n; ++c) {
    if (labels[c] >= 0) members[labels[c]].push_back(c);
  }
  auto neighbours_of = [&](int i) {
    const int r = i / cols, c = i % cols;
    return std::array<int, 4>{c > 0 ? i - 1 : -1, c + 1 < cols ? i + 1 : -1,
                              r > 0 ? i - cols : -1, r + 1 < grid.rows ? i + cols : -1};
  };
  int next_label = segments;
  int32_t splits = 0;
  std::vector<uint8_t> layer(n, 0);  // 1 front, 2 back, for the segment at hand
  // Back pieces left out as more of a support: a board's piece bordering the wall's piece
  // left out before it is support too.
  std::vector<uint8_t> left_as_support(n, 0);
  // Segments to try, each with its cells; a front layer is tried again (a calendar on a board
  // on a wall: the wall parts first, then the board).
  std::vector<std::vector<int>> work;
  for (int s = segments - 1; s >= 0; --s) work.push_back(std::move(members[s]));
  int tries_left = kMaxSplitsPerSegment * segments;
  while (!work.empty() && tries_left-- > 0) {
    const std::vector<int> cells = std::move(work.back());
    work.pop_back();
    if (cells.size() < 2 * static_cast<size_t>(min_cells)) continue;
    std::vector<int> with_normal;
    for (int c : cells) {
      if (grid.HasNormal(c)) with_normal.push_back(c);
    }
    const PlaneFit all = FitPlane(grid, with_normal);
    if (!all.ok) continue;
    std::vector<int> facing;
    for (int c : with_normal) {
      if (grid.normals[c].dot(all.normal) >= cos_facing) facing.push_back(c);
    }
    if (static_cast<double>(facing.size()) <
        kMinFacingShare * static_cast<double>(with_normal.size())) {
      continue;
    }
    // Parallel layers share their normal: the mean of the cells' normals is that of both,
    // where a plane fitted through both tilts towards the back layer's side.
    Eigen::Vector3f normal_sum = Eigen::Vector3f::Zero();
    Eigen::Vector3f point_sum = Eigen::Vector3f::Zero();
    for (int c : facing) {
      normal_sum += grid.normals[c];
      point_sum += grid.points[c];
    }
    if (facing.empty() || normal_sum.norm() < 1e-6f) continue;
    const Eigen::Vector3f normal = normal_sum.normalized();
    const float d = -normal.dot(point_sum / static_cast<float>(facing.size()));
    const std::optional<LayerSplit> layers =
        SplitParallelLayers(grid, facing, normal, d, min_cells);
    if (!layers.has_value()) continue;
    size_t front_count = 0, back_count = 0;
    for (int c : cells) {
      const bool front = normal.dot(grid.points[c]) + d > layers->split_height;
      layer[c] = front ? 1 : 2;
      (front ? front_count : back_count) += 1;
    }
    // Two layers of one colour are faces of one thing.
    Eigen::Vector3f front_lab = Eigen::Vector3f::Zero(), back_lab = Eigen::Vector3f::Zero();
    for (int c : cells) (layer[c] == 1 ? front_lab : back_lab) += grid.lab[c];
    Eigen::Vector3f lab_difference =
        front_lab / static_cast<float>(std::max<size_t>(1, front_count)) -
        back_lab / static_cast<float>(std::max<size_t>(1, back_count));
    lab_difference.x() *= lightness;
    const bool one_colour = lab_difference.norm() < kMinColorDistance;
    // The back's outline: how much of it borders the front.
    size_t outline = 0, on_front = 0;
    for (int c : cells) {
      if (layer[c] != 2) continue;
      for (int j : neighbours_of(c)) {
        if (j >= 0 && layer[j] == 2) continue;
        ++outline;
        on_front += j >= 0 && layer[j] == 1;
      }
    }
    const bool enclosed = outline > 0 && static_cast<double>(on_front) >
                                             kMaxEnclosedShare * static_cast<double>(outline);
    if (front_count >= static_cast<size_t>(min_cells) &&
        back_count >= static_cast<size_t>(min_cells) && !enclosed && !one_colour) {
      for (int c : cells) stacked[c] = 2 * splits + (layer[c] == 1 ? 1 : 0);
      ++splits;
      // Each 4-connected piece of the back layer is a segment of its own, unless it goes on
      // into a support parallel to it.
      auto parallel_support = [&](int j) {
        if (j < 0) return false;
        if (left_as_support[j]) return true;
        return plane_of[j] >= 0 &&
               std::abs(planes[plane_of[j]].plane.normal.dot(normal)) >= cos_facing;
      };
      for (int seed : cells) {
        if (layer[seed] != 2) continue;
        const int32_t label = next_label++;
        std::vector<int> piece;
        std::vector<int> stack{seed};
        layer[seed] = 0;
        labels[seed] = label;
        size_t piece_outline = 0, on_support = 0;
        while (!stack.empty()) {
          const int c = stack.back();
          stack.pop_back();
          piece.push_back(c);
          for (int j : neighbours_of(c)) {
            if (j >= 0 && layer[j] == 2) {
              layer[j] = 0;
              labels[j] = label;
              stack.push_back(j);
            } else if (j < 0 || (labels[j] != label && layer[j] != 1)) {
              ++piece_outline;
              on_support += parallel_support(j);
            }
          }
        }
        if (on_support > 0 && static_cast<double>(on_support) >=
                                  kMinSupportBorder * static_cast<double>(piece_outline)) {
          for (int c : piece) {
            labels[c] = kNoLabel;
            left_as_support[c] = 1;
          }
        }
      }
      std::vector<int> front;
      for (int c : cells) {
        if (layer[c] == 1) front.push_back(c);
      }
      for (int c : cells) layer[c] = 0;
      work.push_back(std::move(front));
      continue;
    }
    for (int c : cells) layer[c] = 0;
  }
  if (next_label == segments) return segments;
  return RelabelInRasterOrder(labels, next_label);
}

int DropSegmentsRunningIntoStructure(const CellGrid& grid, const std::vector<float>& rise,
                                     const std::vector<int>& plane_of,
                                     const std::vector<DetectedPlane>& planes, float tol_abs,
                                     float tol_m2, int min_edges, float min_rise,
                                     float cos_concave, std::vector<int32_t>& labels,
                                     int segments) {
  if (min_edges <= 0 || segments == 0) return segments;
  const int n = grid.size();
  auto joined = [&](int a, int b) {
    return grid.Continuous(a, b) && !IsConcaveEdge(grid, a, b, cos_concave);
  };
  // Most frames have no segment beside a cell beyond the limit: then only planes above count,
  // and the surfaces beyond need no grouping.
  bool touches_beyond = false;
  for (int r = 0; r < grid.rows && !touches_beyond; ++r) {
    for (int col = 0; col < grid.cols && !touches_beyond; ++col) {
      const int i = r * grid.cols + col;
      for (int j : {col + 1 < grid.cols ? i + 1 : -1, r + 1 < grid.rows ? i + grid.cols : -1}) {
        if (j < 0) continue;
        touches_beyond |= (labels[i] >= 0 && rise[j] > 0.0f) || (labels[j] >= 0 && rise[i] > 0.0f);
      }
    }
  }
  // The surfaces beyond the limit, and how high each rises.
  DisjointSets beyond(touches_beyond ? n : 0);
  for (int r = 0; r < grid.rows && touches_beyond; ++r) {
    for (int col = 0; col < grid.cols; ++col) {
      const int i = r * grid.cols + col;
      if (rise[i] <= 0.0f) continue;
      for (int j : {col + 1 < grid.cols ? i + 1 : -1, r + 1 < grid.rows ? i + grid.cols : -1}) {
        if (j < 0 || rise[j] <= 0.0f || !joined(i, j)) continue;
        const int a = beyond.Find(i), b = beyond.Find(j);
        if (a != b) beyond.Union(a, b, 0.0f);
      }
    }
  }
  std::vector<float> highest(touches_beyond ? n : 0, 0.0f);
  for (int c = 0; c < n && touches_beyond; ++c) {
    if (rise[c] > 0.0f) highest[beyond.Find(c)] = std::max(highest[beyond.Find(c)], rise[c]);
  }
  std::vector<int> crossings(segments, 0);
  // Whether `other` is higher structure for the segment cell `cell`.
  auto higher = [&](int cell, int other) {
    if (labels[cell] < 0 || labels[other] >= 0) return false;
    if (rise[other] > 0.0f) return highest[beyond.Find(other)] >= min_rise;
    const int k = plane_of[other];
    if (k < 0 || planes[k].plane.vertical) return false;
    const Eigen::Vector3f& p = grid.points[cell];
    return planes[k].plane.HeightOf(p) < -PlaneTolerance(tol_abs, tol_m2, p.z());
  };
  for (int r = 0; r < grid.rows; ++r) {
    for (int col = 0; col < grid.cols; ++col) {
      const int i = r * grid.cols + col;
      for (int j : {col + 1 < grid.cols ? i + 1 : -1, r + 1 < grid.rows ? i + grid.cols : -1}) {
        if (j < 0) continue;
        const int in = higher(i, j) ? i : (higher(j, i) ? j : -1);
        if (in < 0) continue;
        if (joined(in, in == i ? j : i)) ++crossings[labels[in]];
      }
    }
  }
  for (int32_t& label : labels) {
    if (label >= 0 && crossings[label] >= min_edges) label = kNoLabel;
  }
  return RelabelInRasterOrder(labels, segments);
}

int SegmentCells(const CellGrid& grid, const std::vector<uint8_t>& mask,
                 const std::vector<CellKind>& cell_kind, const SegmentationOptions& options,
                 std::vector<int32_t>& labels) {
  const int n = grid.size();
  const int cols = grid.cols;
  const float cos_concave = static_cast<float>(std::cos(options.concave_angle_deg * kDegToRad));
  const float lightness = static_cast<float>(options.lightness_weight);
  auto weighted_lab = [&](int i) {
    Eigen::Vector3f lab = grid.lab[i];
    lab.x() *= lightness;
    return lab;
  };

  // Edges between depth-continuous neighbours not separated by a concave crease, weighted by
  // their colour difference.
  struct Edge {
    float weight;
    int a;
    int b;
  };
  std::vector<Edge> edges;
  edges.reserve(2 * static_cast<size_t>(n));
  for (int r = 0; r < grid.rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int i = r * cols + c;
      if (!mask[i]) continue;
      for (int j : {c + 1 < cols ? i + 1 : -1, r + 1 < grid.rows ? i + cols : -1}) {
        if (j < 0 || !mask[j] || !grid.Continuous(i, j)) continue;
        if (IsConcaveEdge(grid, i, j, cos_concave)) continue;
        edges.push_back({(weighted_lab(i) - weighted_lab(j)).norm(), i, j});
      }
    }
  }
  DisjointSets sets(n);
  auto relabel = [&](std::vector<int32_t>& out) {
    out.assign(n, kNoLabel);
    std::vector<int32_t> label_of_root(n, kNoLabel);
    int32_t count = 0;
    for (int i = 0; i < n; ++i) {
      if (!mask[i]) continue;
      const int root = sets.Find(i);
      if (label_of_root[root] == kNoLabel) label_of_root[root] = count++;
      out[i] = label_of_root[root];
    }
    return count;
  };
  if (options.color_scale <= 0.0) {  // geometry only
    for (const Edge& e : edges) {
      const int a = sets.Find(e.a);
      const int b = sets.Find(e.b);
      if (a != b) sets.Union(a, b, 0.0f);
    }
    return relabel(labels);
  }

  // 1. Colour regions: graph-based merging (Felzenszwalb-Huttenlocher), then tiny regions
  //    into their most similar neighbour.
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) {
    if (x.weight != y.weight) return x.weight < y.weight;
    if (x.a != y.a) return x.a < y.a;
    return x.b < y.b;
  });
  const float k = static_cast<float>(options.color_scale);
  for (const Edge& e : edges) {
    const int a = sets.Find(e.a);
    const int b = sets.Find(e.b);
    if (a == b) continue;
    const float ta = sets.Internal(a) + k / static_cast<float>(sets.Size(a));
    const float tb = sets.Internal(b) + k / static_cast<float>(sets.Size(b));
    if (e.weight <= std::min(ta, tb)) sets.Union(a, b, e.weight);
  }
  for (const Edge& e : edges) {
    const int a = sets.Find(e.a);
    const int b = sets.Find(e.b);
    if (a != b && (sets.Size(a) < options.min_region_cells || sets.Size(b) < options.min_region_cells)) {
      sets.Union(a, b, e.weight);
    }
  }
  std::vector<int32_t> region;
  const int num_regions = relabel(region);

  // 2. Region adjacency: colour regions stay apart only when they look like separate objects:
  //    different mean colour, both large enough, both bounded mostly by physical boundaries
  //    (a print on a box is bounded by colour only), and not meeting at a convex crease (two
  //    faces of one box).
  struct Region {
    int cells = 0;
    Eigen::Vector3f lab_sum = Eigen::Vector3f::Zero();
    int outline = 0;
    int physical = 0;
  };
  struct Shared {
    int edges = 0;
    int convex = 0;
  };
  std::vector<Region> regions(num_regions);
  std::vector<std::map<int, Shared>> adjacent(num_regions);
  for (int r = 0; r < grid.rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int i = r * cols + c;
      if (!mask[i]) continue;
      Region& reg = regions[region[i]];
      ++reg.cells;
      reg.lab_sum += weighted_lab(i);
      const int neighbours[4] = {c > 0 ? i - 1 : -1, c + 1 < cols ? i + 1 : -1,
                                 r > 0 ? i - cols : -1, r + 1 < grid.rows ? i + cols : -1};
      for (int j : neighbours) {
        if (j >= 0 && region[j] == region[i]) continue;
        ++reg.outline;
        if (j < 0) continue;
        const bool physical = cell_kind[j] == CellKind::kInvalid ||
                              cell_kind[j] == CellKind::kPlane || !grid.Continuous(i, j) ||
                              IsConcaveEdge(grid, i, j, cos_concave);
        if (physical) {
          ++reg.physical;
        } else if (mask[j] && j > i) {
          Shared& shared = adjacent[region[i]][region[j]];
          ++shared.edges;
          const bool convex = ClassifyEdge(grid, i, j, cos_concave) == Crease::kConvex;
          shared.convex += convex;
          Shared& mirror = adjacent[region[j]][region[i]];
          mirror = shared;
        }
      }
    }
  }
  const int min_object_cells = MinObjectCells(options, grid.step);
  const float split_distance = static_cast<float>(options.color_split_distance);
  const float min_separation = static_cast<float>(options.min_object_separation);
  auto separate = [&](int a, int b, const Shared& shared, float distance) {
    const Region& ra = regions[a];
    const Region& rb = regions[b];
    if (distance <= split_distance) return false;
    if (ra.cells < min_object_cells || rb.cells < min_object_cells) return false;
    if (ra.physical < min_separation * ra.outline || rb.physical < min_separation * rb.outline) {
      return false;
    }
    return 2 * shared.convex < shared.edges;
  };
  // Most similar mergeable pair first: a heap of pairs, stale entries (an end merged since)
  // skipped. A pair refused now is pushed again when either side merges and changes.
  struct MergePair {
    float distance;
    int a;
    int b;
    uint32_t version_a;
    uint32_t version_b;
    bool operator>(const MergePair& o) const {
      if (distance != o.distance) return distance > o.distance;
      if (a != o.a) return a > o.a;
      return b > o.b;
    }
  };
  std::vector<uint32_t> version(num_regions, 0);
  std::vector<uint8_t> alive(num_regions, 1);
  std::priority_queue<MergePair, std::vector<MergePair>, std::greater<MergePair>> heap;
  auto push = [&](int a, int b) {
    if (a > b) std::swap(a, b);
    const float distance = (regions[a].lab_sum / static_cast<float>(regions[a].cells) -
                            regions[b].lab_sum / static_cast<float>(regions[b].cells))
                               .norm();
    heap.push({distance, a, b, version[a], version[b]});
  };
  for (int a = 0; a < num_regions; ++a) {
    for (const auto& entry : adjacent[a]) {
      if (entry.first > a) push(a, entry.first);
    }
  }
  DisjointSets merged(num_regions);
  while (!heap.empty()) {
    const MergePair top = heap.top();
    heap.pop();
    const int a = top.a;
    const int b = top.b;
    if (!alive[a] || !alive[b] || version[a] != top.version_a || version[b] != top.version_b) {
      continue;
    }
    if (separate(a, b, adjacent[a][b], top.distance)) continue;
    // Merge b into a: sums add, the shared boundary leaves both outlines.
    merged.Union(a, b, 0.0f);  // a < b stays root
    const Shared between = adjacent[a][b];
    regions[a].cells += regions[b].cells;
    regions[a].lab_sum += regions[b].lab_sum;
    regions[a].outline += regions[b].outline - 2 * between.edges;
    regions[a].physical += regions[b].physical;
    adjacent[a].erase(b);
    for (const auto& [c, shared] : adjacent[b]) {
      if (c == a) continue;
      Shared& ac = adjacent[a][c];
      ac.edges += shared.edges;
      ac.convex += shared.convex;
      adjacent[c].erase(b);
      adjacent[c][a] = ac;
    }
    adjacent[b].clear();
    alive[b] = 0;
    ++version[a];
    for (const auto& entry : adjacent[a]) push(a, entry.first);
  }
  labels.assign(n, kNoLabel);
  std::vector<int32_t> label_of_root(num_regions, kNoLabel);
  int32_t count = 0;
  for (int i = 0; i < n; ++i) {
    if (!mask[i]) continue;
    const int root = merged.Find(region[i]);
    if (label_of_root[root] == kNoLabel) label_of_root[root] = count++;
    labels[i] = label_of_root[root];
  }
  return count;
}

std::vector<float> OutlineSeparation(const CellGrid& grid, const std::vector<int32_t>& labels,
                                     int num_segments, const std::vector<CellKind>& cell_kind,
                                     float cos_concave, const std::vector<int32_t>* stacked) {
  std::vector<uint32_t> outline(num_segments, 0);
  std::vector<uint32_t> physical(num_segments, 0);
  const int cols = grid.cols;
  const int rows = grid.rows;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int i = r * cols + c;
      const int32_t label = labels[i];
      if (label == kNoLabel) continue;
      const int neighbours[4] = {c > 0 ? i - 1 : -1, c + 1 < cols ? i + 1 : -1,
                                 r > 0 ? i - cols : -1, r + 1 < rows ? i + cols : -1};
      for (int j : neighbours) {
        if (j < 0) {  // image border: the segment may go on beyond it
          ++outline[label];
          continue;
        }
        if (labels[j] == label) continue;
        if (cell_kind[j] == CellKind::kInvalid || cell_kind[j] == CellKind::kPlane) {
          ++outline[label];
          ++physical[label];
          continue;
        }
        if (stacked != nullptr && (*stacked)[i] >= 0 && (*stacked)[i] / 2 == (*stacked)[j] / 2 &&
            (*stacked)[j] >= 0) {
          // The step between two stacked layers bounds the front one; the back one goes on
          // under it.
          if ((*stacked)[i] % 2 == 0) continue;
          ++outline[label];
          ++physical[label];
          continue;
        }
        if (!grid.Continuous(i, j)) {
          // Behind what is in front of it, the segment may go on: that edge tells nothing.
          if (grid.points[j].z() < grid.points[i].z()) continue;
          ++outline[label];
          ++physical[label];
          continue;
        }
        ++outline[label];
        physical[label] += IsConcaveEdge(grid, i, j, cos_concave);
      }
    }
  }
  std::vector<float> separation(num_segments, 0.0f);
  for (int label = 0; label < num_segments; ++label) {
    if (outline[label] > 0) separation[label] = static_cast<float>(physical[label]) / outline[label];
  }
  return separation;
}

std::vector<Candidate> AssembleCandidates(const Frame& frame, const CameraIntrinsics& intrinsics,
                                          const FrameContext& context, const CellGrid& grid,
                                          const std::vector<int32_t>& labels, int num_segments,
                                          const std::vector<CellKind>& cell_kind,
                                          const std::vector<SupportPlane>& planes,
                                          const AssemblyOptions& options,
                                          const std::vector<int32_t>* stacked) {
  std::vector<Candidate> segments(num_segments);
  if (num_segments == 0) return {};
  const int s = grid.step;
  const int cols = grid.cols;
  const int rows = grid.rows;

  // Cells whose 3x3 neighbourhood holds a label: only their pixels can join a segment.
  std::vector<uint8_t> near(grid.size(), 0);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      if (labels[r * cols + c] == kNoLabel) continue;
      for (int rr = std::max(0, r - 1); rr <= std::min(rows - 1, r + 1); ++rr) {
        for (int cc = std::max(0, c - 1); cc <= std::min(cols - 1, c + 1); ++cc) near[rr * cols + cc] = 1;
      }
    }
  }

  const float fx_inv = static_cast<float>(1.0 / intrinsics.fx);
  const float fy_inv = static_cast<float>(1.0 / intrinsics.fy);
  const float cx = static_cast<float>(intrinsics.cx);
  const float cy = static_cast<float>(intrinsics.cy);
  const uint32_t width = static_cast<uint32_t>(grid.width);
  std::vector<float> x_ray(grid.width);
  for (int x = 0; x < grid.width; ++x) x_ray[x] = (static_cast<float>(x) - cx) * fx_inv;

  // Reserve from the cell counts: each segment gets about the pixels of its cells.
  {
    std::vector<size_t> expected(num_segments, 0);
    for (int i = 0; i < grid.size(); ++i) {
      if (labels[i] != kNoLabel) expected[labels[i]] += grid.pixel_count[i];
    }
    for (int k = 0; k < num_segments; ++k) {
      segments[k].pixels.reserve(expected[k] + expected[k] / 4);
      segments[k].points_camera.reserve(expected[k] + expected[k] / 4);
      segments[k].colors.reserve(expected[k] + expected[k] / 4);
    }
  }

  // Per cell of the current cell row: the valid cells of its 3x3 neighbourhood (own cell
  // first, so it wins ties), and whether a plane passes near enough to test its pixels.
  struct Near {
    int count = 0;
    float z[9];
    int32_t label[9];
    bool uniform = false;  // every cell listed carries the own cell's label
    bool check_planes = false;
  };
  std::vector<Near> near_row(cols);
  const float plane_slack = 0.05f;  // metres: a pixel's height differs from its cell's by less
  for (int y = 0; y < grid.height; ++y) {
    const int r = y / s;
    if (y % s == 0) {
      const int r_lo = std::max(0, r - 1);
      const int r_hi = std::min(rows - 1, r + 1);
      for (int c = 0; c < cols; ++c) {
        Near& nb = near_row[c];
        nb.count = 0;
        const int own = r * cols + c;
        if (!near[own]) continue;
        auto add = [&](int j) {
          if (!grid.Valid(j)) return;
          nb.z[nb.count] = grid.points[j].z();
          nb.label[nb.count] = labels[j];
          ++nb.count;
        };
        add(own);
        for (int rr = r_lo; rr <= r_hi; ++rr) {
          for (int cc = std::max(0, c - 1); cc <= std::min(cols - 1, c + 1); ++cc) {
            if (rr * cols + cc != own) add(rr * cols + cc);
          }
        }
        nb.uniform = grid.Valid(own) && labels[own] != kNoLabel;
        for (int k = 1; k < nb.count && nb.uniform; ++k) nb.uniform = nb.label[k] == nb.label[0];
        // Pixels need the plane test only where a plane passes near the neighbourhood.
        nb.check_planes = false;
        for (int rr = r_lo; rr <= r_hi; ++rr) {
          for (int cc = std::max(0, c - 1); cc <= std::min(cols - 1, c + 1); ++cc) {
            const int j = rr * cols + cc;
            if (!grid.Valid(j)) continue;
            const float tolerance = PlaneTolerance(options.plane_tolerance_abs,
                                                   options.plane_tolerance_per_m2,
                                                   grid.points[j].z()) +
                                    plane_slack;
            for (const SupportPlane& plane : planes) {
              nb.check_planes |= std::abs(plane.HeightOf(grid.points[j])) < tolerance;
            }
          }
        }
      }
    }
    const float* drow = frame.depth.ptr<float>(y);
    const cv::Vec3b* crow = frame.color.ptr<cv::Vec3b>(y);
    const float y_ray = (static_cast<float>(y) - cy) * fy_inv;
    for (int c = 0; c < cols; ++c) {
      const Near& nb = near_row[c];
      if (nb.count == 0) continue;
      const int x_end = std::min(grid.width, (c + 1) * s);
      for (int x = c * s; x < x_end; ++x) {
        const float z = drow[x];
        if (!ValidDepth(z)) continue;
        // The cell whose depth matches best; inside a segment any match will do, as all
        // candidates carry the same label.
        const float threshold = grid.JumpThreshold(z);
        int32_t best_label = kNoLabel;
        float best_diff = std::numeric_limits<float>::infinity();
        if (nb.uniform && std::abs(z - nb.z[0]) <= threshold) {
          best_label = nb.label[0];
          best_diff = 0.0f;
        } else {
          for (int k = 0; k < nb.count; ++k) {
            const float diff = std::abs(z - nb.z[k]);
            if (diff < best_diff) {
              best_diff = diff;
              best_label = nb.label[k];
            }
          }
        }
        if (best_label == kNoLabel || best_diff > threshold) continue;
        const Eigen::Vector3f p(x_ray[x] * z, y_ray * z, z);
        if (nb.check_planes) {
          const float tolerance =
              PlaneTolerance(options.plane_tolerance_abs, options.plane_tolerance_per_m2, z);
          const float front_tolerance =
              PlaneTolerance(options.plane_tolerance_abs, options.plane_tolerance_front_per_m2, z);
          bool on_plane = false;
          for (const SupportPlane& plane : planes) {
            const float h = plane.HeightOf(p);
            // In front of a vertical plane, the tighter tolerance only inside a segment: at an
            // outline, a pixel's noise (several times a cell's) would carry the plane's own
            // pixels into the segment.
            const bool front = plane.vertical && h > 0.0f && nb.uniform;
            on_plane |= std::abs(h) < (front ? front_tolerance : tolerance);
          }
          if (on_plane) continue;
        }
        Candidate& seg = segments[best_label];
        seg.pixels.push_back(static_cast<uint32_t>(y) * width + static_cast<uint32_t>(x));
        seg.points_camera.push_back(p);
        seg.colors.push_back({crow[x][2], crow[x][1], crow[x][0]});
      }
    }
  }

  const std::vector<float> separation =
      OutlineSeparation(grid, labels, num_segments, cell_kind, std::cos(options.concave_angle_rad),
                        stacked);

  // Cells of each segment, and its core: cells whose four neighbours are in it too.
  std::vector<std::vector<int>> cells_of(num_segments);
  std::vector<int> core(num_segments, 0);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int i = r * cols + c;
      const int32_t label = labels[i];
      if (label == kNoLabel) continue;
      cells_of[label].push_back(i);
      core[label] += c > 0 && c + 1 < cols && r > 0 && r + 1 < rows && labels[i - 1] == label &&
                     labels[i + 1] == label && labels[i - cols] == label &&
                     labels[i + cols] == label;
    }
  }
  const Eigen::Isometry3f pose = frame.pose.value_or(Eigen::Isometry3d::Identity()).cast<float>();
  const double image_pixels = static_cast<double>(grid.width) * grid.height;
  std::vector<Candidate> out;
  for (int label = 0; label < num_segments; ++label) {
    Candidate& seg = segments[label];
    const size_t count = seg.pixels.size();
    if (count == 0 || static_cast<int64_t>(count) < options.min_pixels) continue;
    if (static_cast<double>(count) > options.max_pixels_fraction * image_pixels) continue;
    // Longest extent: the spread along the principal axis, on the segment's cells (a cell
    // is the mean of its pixels, so this is exact to about a cell, and 1/step² the work).
    const std::vector<int>& cells = cells_of[label];
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int c : cells) mean += grid.points[c].cast<double>();
    mean /= static_cast<double>(cells.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int c : cells) {
      const Eigen::Vector3d q = grid.points[c].cast<double>() - mean;
      cov += q * q.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
    const Eigen::Vector3f axis = solver.eigenvectors().col(2).cast<float>();
    float lo = std::numeric_limits<float>::infinity();
    float hi = -lo;
    for (int c : cells) {
      const float t = axis.dot(grid.points[c]);
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
    const float extent = hi - lo;
    if (options.max_extent > 0.0f && extent > options.max_extent) continue;
    // Slivers along creases and occlusion edges are a cell or two wide: no core.
    if (core[label] < options.min_core_fraction * static_cast<float>(cells.size())) continue;

    float size_score = 1.0f;
    if (extent < options.min_object_extent) {
      size_score = extent / options.min_object_extent;
    } else if (extent > options.max_object_extent) {
      size_score = options.max_object_extent / extent;
    }
    seg.objectness = std::clamp(separation[label] * size_score, 0.0f, 1.0f);
    seg.frame_id = context.frame_id;
    seg.sequence_id = context.sequence_id;
    seg.timestamp = frame.timestamp;
    seg.frame_kept = context.frame_kept;
    seg.image_width = grid.width;
    seg.image_height = grid.height;
    seg.pose = frame.pose.value_or(Eigen::Isometry3d::Identity());
    seg.support_planes = planes;
    seg.points_world.reserve(count);
    for (const Eigen::Vector3f& p : seg.points_camera) seg.points_world.push_back(pose * p);
    out.push_back(std::move(seg));
  }
  std::sort(out.begin(), out.end(),
            [](const Candidate& a, const Candidate& b) { return a.pixels[0] < b.pixels[0]; });
  constexpr size_t kMaxCandidates = size_t{1} << 12;
  if (out.size() > kMaxCandidates) out.resize(kMaxCandidates);
  for (size_t k = 0; k < out.size(); ++k) out[k].id = (context.frame_id << 12) | k;
  return out;
}

}  // namespace lrod::discovery::internal
