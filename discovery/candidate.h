#pragma once
// An object candidate h_i = {h_rgb, h_P, h_Phi} (paper §II-A): the pixels it covers, its 3D
// points, and the metadata and cached descriptors that constraints read. Shared by the pipeline,
// the constraints and the evaluation.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace lrod::discovery {

// A plane n·x + d = 0 in the camera frame, oriented so that n·x + d > 0 is "above" (the side
// the camera sees). `vertical` marks walls and boards, false marks floors, tables, shelves.
struct SupportPlane {
  Eigen::Vector3f normal = Eigen::Vector3f::UnitY();  // unit length
  float d = 0.0f;
  bool vertical = false;
  uint32_t inliers = 0;  // points of the frame on the plane
  // Signed distance of a camera-frame point to the plane (positive above it).
  float HeightOf(const Eigen::Vector3f& p) const { return normal.dot(p) + d; }
};

// FPFH descriptors (33 bins, PCL's FPFHSignature33 layout) computed on voxel centres.
struct FpfhSet {
  float voxel_size = 0.0f;  // metres; 0 = not computed
  std::vector<Eigen::Vector3f> centres;          // world frame, one per descriptor
  std::vector<std::array<float, 33>> descriptors;
  bool empty() const { return descriptors.empty(); }
};

// PCA shape features of [16] (Lalonde et al.): from eigenvalues l1 >= l2 >= l3 of the point
// covariance, linearity = (l1-l2)/l1, planarity = (l2-l3)/l1, scatterness = l3/l1.
struct ShapeFeatures {
  float linearity = 0.0f;
  float planarity = 0.0f;
  float scatterness = 0.0f;
};

// The occupied cells of a voxel grid over the world-frame points, for Θstatic: each key packs
// the three integer cell coordinates (floor(x / voxel_size), 21 bits each, offset to be
// non-negative), sorted ascending and unique, so two sets intersect in one linear merge.
struct VoxelOccupancy {
  float voxel_size = 0.0f;  // metres; 0 = not computed
  std::vector<uint64_t> keys;
};

// Descriptors computed once per candidate (or partial model) and cached here; features.h
// computes them. A constraint that finds one absent computes it on a local copy.
struct CandidateFeatures {
  // Normalised joint LAB histograms (sum 1), bins^3 entries, index (l*bins + a)*bins + b.
  std::vector<float> lab_histogram_6;   // 6 bins per channel: the local step
  std::vector<float> lab_histogram_10;  // 10 bins per channel: the global step
  FpfhSet fpfh_1cm;  // local step
  FpfhSet fpfh_3mm;  // global step
  // Extent along the sides of the box fitted to the points' surfaces (ComputeGeometry),
  // descending (metres); extent[0] is the longest dimension.
  Eigen::Vector3f extent = Eigen::Vector3f::Zero();
  ShapeFeatures shape;
  // Eigenvalues l1 >= l2 >= l3 of the world-frame point covariance (m^2); sqrt(l3) is the RMS
  // distance of the points to their least-squares plane (Θplanar).
  Eigen::Vector3f eigenvalues = Eigen::Vector3f::Zero();
  Eigen::Vector3f centroid_world = Eigen::Vector3f::Zero();
  uint32_t num_points = 0;          // points the geometry was computed from
  // World-frame axis-aligned bounds of the finite points (zero when there are none): the global
  // step's blocking box.
  Eigen::Vector3f bounds_lo = Eigen::Vector3f::Zero();
  Eigen::Vector3f bounds_hi = Eigen::Vector3f::Zero();
  // extent, shape, eigenvalues, centroid, num_points and bounds are valid.
  bool geometry_computed = false;
  VoxelOccupancy occupancy;         // Θstatic, 2 cm by default
  // Mean colour in OpenCV's 8-bit CIE-LAB (L 0..255, a and b offset by 128), of the mean RGB:
  // the global step's colour blocking. Valid when mean_lab_computed.
  Eigen::Vector3f mean_lab = Eigen::Vector3f::Zero();
  bool mean_lab_computed = false;
  // Θcolocated's box: per world axis, the `trimmed_box_fraction` and 1 - `trimmed_box_fraction`
  // quantiles of the points. Valid when trimmed_box_fraction >= 0 (the trim it was computed
  // with) and trimmed_box_valid (false: fewer than 3 points).
  Eigen::Vector3f trimmed_lo = Eigen::Vector3f::Zero();
  Eigen::Vector3f trimmed_hi = Eigen::Vector3f::Zero();
  float trimmed_box_fraction = -1.0f;
  bool trimmed_box_valid = false;
};

struct Candidate {
  uint64_t id = 0;           // unique within a run
  uint64_t frame_id = 0;     // index of the frame in its stream
  uint64_t sequence_id = 0;  // Θseq: the sequence the frame belongs to
  double timestamp = 0.0;    // seconds
  bool frame_kept = true;    // Θmotion: the motion filter kept the frame

  // Pixel mask: linear indices (row * image_width + col), ascending.
  int image_width = 0;
  int image_height = 0;
  std::vector<uint32_t> pixels;

  // 3D points, one per entry of `pixels` when made from a frame (merged models may have more).
  std::vector<Eigen::Vector3f> points_camera;
  std::vector<Eigen::Vector3f> points_world;
  std::vector<std::array<uint8_t, 3>> colors;  // RGB per point

  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // camera-to-world of its frame

  // The support planes found in the candidate's frame (camera frame), for Θsupport.
  std::vector<SupportPlane> support_planes;
  float objectness = 0.0f;  // score of the candidate generator, [0, 1]

  CandidateFeatures features;
};

}  // namespace lrod::discovery
