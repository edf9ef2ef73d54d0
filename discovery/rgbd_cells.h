#pragma once
// Internal to the candidate generators (candidate_generator.h): the frame at reduced resolution
// ("cells" of step x step pixels), the support-plane search on those cells, the colour/geometry
// over-segmentation of a cell mask, and the assembly of full-resolution candidates from cell
// labels. Not a public API; the generators are.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "dataset/frame.h"
#include "discovery/candidate.h"

namespace lrod::discovery {
struct FrameContext;
struct SegmentationOptions;
struct PlaneSearchOptions;
}  // namespace lrod::discovery

namespace lrod::discovery::internal {

inline constexpr int32_t kNoLabel = -1;

// The frame at reduced resolution. Cell (row, col) covers pixels [row*step, row*step+step) x
// [col*step, col*step+step), clipped to the image.
struct CellGrid {
  int step = 1;
  int cols = 0;
  int rows = 0;
  int width = 0;   // full resolution
  int height = 0;
  float fx = 1.0f;  // focal lengths of the full-resolution image, pixels
  float fy = 1.0f;
  // Mean camera-frame point of the block's pixels that agree in depth with the block's
  // reference pixel; z == 0 where the block has no depth.
  std::vector<Eigen::Vector3f> points;
  // Unit surface normal facing the camera (n·p < 0); zero where it cannot be estimated.
  std::vector<Eigen::Vector3f> normals;
  // CIE L*a*b* of the same pixels (L in [0, 100], a and b in about [-127, 127]).
  std::vector<Eigen::Vector3f> lab;
  // Number of full-resolution pixels averaged into the cell.
  std::vector<uint16_t> pixel_count;
  // Depth continuity: neighbouring cells at depth z are one surface when their depths differ by
  // less than depth_noise + depth_step_ratio * z * step.
  float depth_noise = 0.0f;
  float depth_step_ratio = 0.0f;
  // Cells between the points of a normal's central differences, and beside a crease.
  int normal_radius = 1;

  int size() const { return cols * rows; }
  bool Valid(int c) const { return points[c].z() > 0.0f; }
  bool HasNormal(int c) const { return normals[c].squaredNorm() > 0.5f; }
  float JumpThreshold(float z, int cells_apart = 1) const {
    return depth_noise + depth_step_ratio * z * static_cast<float>(step * cells_apart);
  }
  bool Continuous(int a, int b, int cells_apart = 1) const {
    const float za = points[a].z();
    const float zb = points[b].z();
    return za > 0.0f && zb > 0.0f &&
           std::abs(za - zb) < JumpThreshold(std::min(za, zb), cells_apart);
  }
};

// Checks what every generator needs from a frame: CV_32FC1 depth, CV_8UC3 colour of the same
// size, intrinsics of that size with positive focal lengths, a frame id that fits the id layout.
absl::Status ValidateFrameInput(const Frame& frame, const CameraIntrinsics& intrinsics,
                                const FrameContext& context);

// Builds the cell grid (points, colours, normals) of a validated frame.
CellGrid BuildCellGrid(const Frame& frame, const CameraIntrinsics& intrinsics,
                       const SegmentationOptions& options);

// A support plane found on the cells, with the extent of its inliers.
struct DetectedPlane {
  SupportPlane plane;
  // Orthonormal basis of the plane and a point on it; the convex hull of the inlier cells in
  // those coordinates (counter-clockwise), with inward unit edge normals for inside tests.
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Vector3f axis_u = Eigen::Vector3f::UnitX();
  Eigen::Vector3f axis_v = Eigen::Vector3f::UnitZ();
  std::vector<Eigen::Vector2f> hull;
  std::vector<Eigen::Vector2f> hull_inward_normals;
  float area = 0.0f;  // m², of the hull
  std::vector<int> cells;  // the inlier cells, in raster order
  // True when `p` projects into the hull grown by `margin` metres.
  bool InsideHull(const Eigen::Vector3f& p, float margin) const;
};

// The large horizontal and vertical planes of the frame (paper §VI-A), largest first, then the
// horizontal one found by height at a grazing angle (options.grazing_angle_deg), if any. `up` is
// the camera-frame up direction when known (pose and world up given), else zero: then the
// largest plane within options.max_camera_tilt_deg of options.camera_up_hint defines up.
std::vector<DetectedPlane> DetectSupportPlanes(const CellGrid& grid,
                                               const PlaneSearchOptions& options,
                                               const Eigen::Vector3f& up);

// Two parallel layers among `cells`, given the plane (unit normal towards the camera, d)
// fitted through both: Otsu's two classes of the cells' signed distances must lie at least
// 8 mm and 3 times either class's spread apart (one noisy plane splits at about 2.7), and a
// smoothed histogram of the distances (2 mm bins) must fall between the classes' peaks to half
// the lower one. The layers part at that valley; each class holds at least min_cells cells.
// None when there are no two layers.
struct LayerSplit {
  std::vector<int> front;  // nearer the camera, ascending
  std::vector<int> back;   // ascending
  double split_height = 0.0;  // signed distance from the plane where the layers part
};
std::optional<LayerSplit> SplitParallelLayers(const CellGrid& grid, const std::vector<int>& cells,
                                              const Eigen::Vector3f& normal, float d,
                                              int min_cells);

// The front of two parallel layers among `cells` (a pin board 1.5 cm in front of its wall,
// both within one smooth region's tolerance), given the plane fitted through both
// (SplitParallelLayers); each layer must hold min_cells cells and the front one cover
// min_area m². Otherwise empty. The cells come in ascending order.
std::vector<int> FrontLayer(const CellGrid& grid, const std::vector<int>& cells,
                            const Eigen::Vector3f& normal, float d, int min_cells, double min_area);

// Removes the planes that are large flat faces of objects standing on a larger horizontal
// support (PlaneSearchOptions::min_support_spacing): horizontal ones less than `min_spacing`
// above it over its hull, vertical ones with 95% of their cells between `slack` below it and
// `max_height` above it and their centre 5 cm inside its hull. 0 min_spacing keeps every plane.
void DropFacesOfObjects(const CellGrid& grid, std::vector<DetectedPlane>& planes, float min_spacing,
                        float max_height, float slack);

// Distance below which a point at depth z lies on a plane: abs + per_m2 * z².
inline float PlaneTolerance(float abs, float per_m2, float z) { return abs + per_m2 * z * z; }

// What a cell is, for the boundaries of segments.
enum class CellKind : uint8_t { kInvalid, kPlane, kFree };

// Segments the cells where mask != 0 (labels 0..n-1 in raster order of their first cell,
// kNoLabel elsewhere). Neighbours join when they are depth-continuous and not across a concave
// crease sharper than options.concave_angle_deg. Inside those, graph-based colour merging
// (Felzenszwalb & Huttenlocher, scale options.color_scale) gives colour regions; touching
// regions then merge, most similar first, unless they look like separate objects: mean colours
// further apart than color_split_distance, both large enough for a candidate, both bounded by
// physical boundaries (missing depth, planes, jumps, concave creases) for at least
// min_object_separation of their outline, and not meeting at a convex crease. Returns n.
int SegmentCells(const CellGrid& grid, const std::vector<uint8_t>& mask,
                 const std::vector<CellKind>& cell_kind, const SegmentationOptions& options,
                 std::vector<int32_t>& labels);

// Joins the inside of an open container (a pot, a mug, a bowl) to its outer wall: segmentation
// cuts them apart at the near rim, where the depth jumps by the container's width. Segment B
// joins A when B lies beyond A across a depth jump along most of their shared edge, both reach
// the same height (the rim) within 2 cm, B's horizontal centre lies within A's horizontal
// extent (twice its largest distance from its centre) from A's, and either B's lowest cell is
// at least 1.5 cm above A's (the inside does not reach the support, an object behind A stands
// on it) or B is concave: at least 4 in 5 of its cells with a normal (8 at least) turn it
// toward B's centroid by more than 0.1 of their distance to it, cells within 1 cm of it aside.
// An object behind is convex or flat; a bowl's outer wall curves away underneath, so its
// inside reaches lower than the wall seen. Two concave segments that meet without a depth jump
// are pieces of one inside (a bowl's floor cut from its walls) and join too. Heights are along
// `up` (camera frame).
// Relabels in raster order of each segment's first cell and returns the new count.
int JoinContainerInsides(const CellGrid& grid, const Eigen::Vector3f& up, std::vector<int32_t>& labels,
                         int segments);

// Splits a segment that is two flat things stacked: a notepad on a pin board whose plane the
// search missed, a book on a book. The segment must face one way (at least 70% of its cells
// with a normal within 20° of the plane fitted through them), and those cells must hold two
// parallel layers (SplitParallelLayers along their mean normal, each of as many cells as a
// candidate needs: min_pixels, min_region_cells). Every cell of the segment then goes to the
// layer on its side of the split. The back layer becomes segments of its own (its 4-connected
// pieces), unless the layers' mean colours (L* weighted by lightness_weight) lie under 5 apart
// (two faces of one thing) or the front encloses the back (more than 60% of the back's outline
// borders the front: a tray's floor inside its rim, a plate's middle): one object. A back piece
// that borders cells of a plane parallel to it (`plane_of`: index into `planes`, -1 off every
// plane; normals within 20°) along at least a fifth of its outline, its edges to the front
// aside, is more of that support (a pin board the wall's fit took in part) and no segment; so
// is one bordering a piece left out so. The front layer is then tried again (a calendar on a
// board on a wall: the wall parts first, then the board), three tries per segment on average.
// `stacked` gets, for each cell of a split segment, 2 k + 1 (front) or 2 k (back), k counting
// the splits (a cell split twice keeps its last split's); -1 elsewhere: the step between the
// layers is a physical edge of the front one (OutlineSeparation). Relabels in raster order of
// each segment's first cell and returns the new count.
int SplitStackedLayers(const CellGrid& grid, const SegmentationOptions& options,
                       const std::vector<int>& plane_of, const std::vector<DetectedPlane>& planes,
                       std::vector<int32_t>& labels, int segments, std::vector<int32_t>& stacked);

// Drops the segments that run on into structure higher than themselves: at least `min_edges`
// neighbouring pairs, depth-continuous and not across a concave crease (cos_concave as
// SegmentCells), of a segment cell and either
// - a cell beyond the height limit over a support (`rise` > 0: by how much) whose surface, so
//   joined to its neighbours, rises at least `min_rise` beyond the limit (the rest of a wall,
//   not the top of a box whose own shelf went unseen), or
// - a cell on a horizontal plane (`plane_of`: index into `planes`, -1 off every plane) that the
//   segment cell lies below by more than the plane tolerance tol_abs + tol_m2 z² (a panel or a
//   board's edge meeting the shelf above).
// Such a segment is the foot of something taller than the limit, or part of the furniture.
// 0 min_edges keeps every segment. Relabels in raster order of each segment's first cell and
// returns the new count.
int DropSegmentsRunningIntoStructure(const CellGrid& grid, const std::vector<float>& rise,
                                     const std::vector<int>& plane_of,
                                     const std::vector<DetectedPlane>& planes, float tol_abs,
                                     float tol_m2, int min_edges, float min_rise,
                                     float cos_concave, std::vector<int32_t>& labels,
                                     int segments);

// Per segment, the share of its outline on the cells (edges to cells of other labels, and the
// image border) that is a physical boundary: missing depth, a plane, a depth jump down to
// something further away, or a concave crease. A jump up to something nearer, which hides what
// lies behind it, is left out of the outline. With `stacked` (SplitStackedLayers), the edge
// from a front layer to its back one is physical, and the back's edge to its front one is left
// out. 0 for a segment without outline.
std::vector<float> OutlineSeparation(const CellGrid& grid, const std::vector<int32_t>& labels,
                                     int num_segments, const std::vector<CellKind>& cell_kind,
                                     float cos_concave,
                                     const std::vector<int32_t>* stacked = nullptr);

// Turns cell labels into full-resolution candidates: each pixel with depth takes the label of
// the cell among its 3x3 neighbourhood whose depth it matches best (if that match is within the
// continuity threshold); pixels within `plane_tolerance` of a plane are left out. Candidates
// with fewer than min_pixels or more than max_pixels_fraction of the image, or longer than
// max_extent, are dropped. `cell_kind` marks invalid/plane cells for the objectness score.
struct AssemblyOptions {
  int min_pixels = 0;
  double max_pixels_fraction = 1.0;
  float max_extent = 0.0f;       // metres; <= 0: no limit
  float min_core_fraction = 0.0f;
  float min_object_extent = 0.0f;
  float max_object_extent = 0.0f;
  float plane_tolerance_abs = 0.0f;
  float plane_tolerance_per_m2 = 0.0f;
  // In front of a vertical plane (PlaneSearchOptions::vertical_front_distance_per_m2).
  float plane_tolerance_front_per_m2 = 0.0f;
  float concave_angle_rad = 0.0f;  // as SegmentCells, for the outline of the objectness
};
std::vector<Candidate> AssembleCandidates(const Frame& frame, const CameraIntrinsics& intrinsics,
                                          const FrameContext& context, const CellGrid& grid,
                                          const std::vector<int32_t>& labels, int num_segments,
                                          const std::vector<CellKind>& cell_kind,
                                          const std::vector<SupportPlane>& planes,
                                          const AssemblyOptions& options,
                                          const std::vector<int32_t>* stacked = nullptr);

}  // namespace lrod::discovery::internal
