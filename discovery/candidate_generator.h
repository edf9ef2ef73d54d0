#pragma once
// Candidate generation (paper §III step 1, §VI-A): one RGB-D frame in, object candidates out.
// Several generators are registered by name and chosen by configuration:
//
//   "planes"          (default) support planes, horizontal (tables, floors, shelves) and
//                     vertical (walls, boards); the segments 0-0.5 m above them
//   "depth_segments"  no plane model: depth-continuous, convex, colour-coherent segments, for
//                     scenes without support planes
//
//   LROD_ASSIGN_OR_RETURN(auto generator,
//                         CandidateGeneratorRegistry::Builtin().Create("planes", options_json));
//   LROD_ASSIGN_OR_RETURN(std::vector<Candidate> candidates,
//                         generator->Generate(frame, intrinsics, {frame_id, sequence_id, kept}));
//
// How (both generators; "planes" adds steps 2-3):
//   1. Cells: the frame at 1/step resolution (default 4: 160x120 cells for 640x480); a cell is
//      the mean point and colour of its pixels that agree in depth; normals from central
//      differences.
//   2. Support planes: regions of smooth normals, trimmed and refitted robustly, gathering
//      every cell on the plane; kept when large (min_plane_area) and horizontal (normal up)
//      or vertical. Up comes from the pose and world_up, else from the largest plane near the
//      image's up direction. A table seen at a grazing angle, whose normals and depth
//      continuity fail, is found by the height of its cells along up (grazing_angle_deg).
//      Large flat faces of objects standing on a support (a keyboard's top, a monitor's
//      screen) are no supports (min_support_spacing).
//   3. Cells between a plane and max_height above it (inside a horizontal plane's convex hull;
//      max_height_vertical in front of a vertical one, facing out from it) are the foreground;
//      cells on a plane are not.
//   4. Segments: depth-continuous neighbours, cut at concave creases, then a colour
//      over-segmentation whose regions merge back unless they look like separate objects
//      (SegmentationOptions). "planes" then joins the inside of an open container to its
//      outer wall (join_container_insides) and splits a flat thing from the flat one of
//      another colour it lies on, 1 cm or more behind it (split_stacked_layers).
//   5. Full resolution: every pixel takes the label of the neighbouring cell whose depth it
//      matches best and is dropped when on a plane; tiny, huge and sliver segments are dropped.
// They leave Candidate::features empty: descriptors are computed by ComputeFeatures, which the
// pipeline calls. Generate is const and thread-safe. Speed, 640x480, one core (candidates_bench):
// about 5 ms per mOSD tabletop frame, 7 ms per 7-Scenes kitchen frame at step 4.
//
// Objectness (Candidate::objectness, [0, 1]) = separation * size plausibility, where
//   separation       the share of the segment's outline (cell edges to non-segment cells) that
//                    is a physical boundary: missing depth, a depth jump down to something
//                    further away, a support plane, a concave crease, or the step down to the
//                    layer a split stacked segment lies on; outline against the
//                    image border or a colour-only split counts 0, and a jump up to something
//                    nearer, behind which the segment may go on, is left out
//                    (internal::OutlineSeparation). An object standing on a table scores about
//                    1, a patch of a larger surface cut out by colour or seen between the
//                    things in front of it about 0.
//   size             1 when the segment's longest extent lies in [min_object_extent,
//                    max_object_extent], falling off linearly (as the ratio) outside.
// Both are measured on the cells. It does not tell a free-standing object from a piece of a
// table bounded by objects and missing depth (depth_segments keeps such pieces when they are
// smaller than its size limits).

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "dataset/frame.h"
#include "discovery/candidate.h"

namespace lrod::discovery {

// Where the frame sits in its stream; copied onto every candidate.
struct FrameContext {
  uint64_t frame_id = 0;  // candidate ids are (frame_id << 12) | k, so frame_id < 2^52
  uint64_t sequence_id = 0;
  bool frame_kept = true;
};

// Options shared by the generators: the cell grid, the over-segmentation, the size filters.
struct SegmentationOptions {
  // Cell size in pixels: planes and segments are found on step x step blocks (4 on 640x480
  // gives 160x120 cells); masks and points stay at full resolution. Default 4, in [1, 16].
  int step = 4;
  // Depth continuity: neighbouring cells at depth z (metres) belong to one surface when their
  // depths differ by less than depth_noise + depth_step_ratio * z * step.
  // Defaults 0.005 m and 0.005 (a surface up to ~70° from facing the camera stays connected).
  double depth_noise = 0.005;
  double depth_step_ratio = 0.005;
  // Normals come from central differences of cells about this many pixels apart (at least one
  // cell); creases are judged on the cells that far beside an edge. Default 4, [1, 32].
  int normal_radius_px = 4;
  // Neighbouring cells whose normals differ by more than this across a concave crease (the
  // edge between a box and the table, or between stacked objects) are split. Judged on the
  // cells beside the edge, so a crease blurred by the normal estimate still counts. A surface
  // that bends on evenly beyond both sides (a bowl's inside, up to 30° across) is no crease.
  // Default 15°, (0, 180]; 180 disables the split.
  double concave_angle_deg = 15.0;
  // Colour over-segmentation, step 1: graph-based colour regions (Felzenszwalb-Huttenlocher on
  // the cells), scale k of the merge threshold Int(C) + k / |C| in L*a*b* units x cells; larger
  // gives fewer, larger regions. Default 300. 0 disables colour splitting altogether.
  double color_scale = 300.0;
  // Weight of L* against a*b* in colour distances: below 1 makes shading matter less than hue.
  // Default 0.5, [0, 1].
  double lightness_weight = 0.5;
  // Colour regions smaller than this many cells join their most similar neighbour. Default 6.
  int min_region_cells = 6;
  // Step 2: touching colour regions merge back, most similar first, unless they look like two
  // objects: mean colours (weighted L*a*b*) further apart than color_split_distance, each
  // large enough for a candidate (min_pixels), each bounded by physical boundaries (missing
  // depth, a plane, a depth jump, a concave crease) along at least min_object_separation of its
  // outline (a print on a box is bounded by colour only), and not meeting at a convex crease
  // (two faces of one box). Defaults 20 and 0.5, [0, 1]: conservative, since textured objects
  // are far more common than touching objects of different colour.
  double color_split_distance = 20.0;
  double min_object_separation = 0.5;
  // Candidates with fewer full-resolution pixels than this are dropped. Default 300.
  int min_pixels = 300;
  // Candidates covering more than this share of the image are dropped. Default 0.3, (0, 1].
  double max_pixels_fraction = 0.3;
  // Candidates whose longest extent (along the principal axis of their points) exceeds this
  // are dropped, metres. Default 1.0; 0 disables.
  double max_extent = 1.0;
  // Candidates with fewer than this share of core cells (all four neighbours in the candidate)
  // are dropped: slivers one or two cells wide left along creases and occlusion edges. Default
  // 0.1, [0, 1].
  double min_core_fraction = 0.1;
  // Size plausibility of objectness: extents in [min, max] metres score 1. Defaults 0.03, 0.5.
  double min_object_extent = 0.03;
  double max_object_extent = 0.5;

  absl::Status Validate() const;
};
void to_json(nlohmann::json& j, const SegmentationOptions& o);
void from_json(const nlohmann::json& j, SegmentationOptions& o);

// The support-plane search of the "planes" generator.
struct PlaneSearchOptions {
  // Neighbouring cells grow one planar region when their normals differ by less than this.
  // Default 8°, (0, 45].
  double smooth_angle_deg = 8.0;
  // A cell lies on a plane when its distance is below abs + per_m2 * z² (metres, z its depth):
  // the Kinect's depth error grows with z². Defaults 0.006 m and 0.004 m⁻¹.
  double inlier_distance = 0.006;
  double inlier_distance_per_m2 = 0.004;
  // What lies in front of a vertical plane (a wall, a board) is on it only within
  // inlier_distance + vertical_front_distance_per_m2 * z²: flat things hanging on a board
  // (a calendar 1.1 cm thick) stand out of it further away than the full tolerance allows
  // (1.1 m), and a board stays out of its wall's plane; what lies behind a plane (the wall
  // behind a board) keeps the full tolerance. Default 0.001 (2.2 m for 1.1 cm), [0, 1];
  // inlier_distance_per_m2 makes the tolerance symmetric.
  double vertical_front_distance_per_m2 = 0.001;
  // A support plane covers at least this area (convex hull of its inliers, m²) and this many
  // cells. Defaults 0.1 m² (more than a book, less than a visible table top) and 50.
  double min_plane_area = 0.1;
  int min_plane_cells = 50;
  // Which way is up. With a pose and world_up set, up = pose⁻¹ · world_up. Otherwise the
  // largest plane whose normal lies within max_camera_tilt_deg of camera_up_hint (camera frame;
  // default (0, -1, 0), image up) defines up; with none, the hint is up. Default tilt 60°.
  std::optional<std::array<double, 3>> world_up;  // default none (poses' up unknown)
  std::array<double, 3> camera_up_hint = {0.0, -1.0, 0.0};
  double max_camera_tilt_deg = 60.0;
  // A plane is horizontal within this angle of up, vertical within it of perpendicular; other
  // planes are no support. Default 15°, (0, 45].
  double orientation_tolerance_deg = 15.0;
  // Keep vertical planes (walls, boards) as supports. Default true.
  bool find_vertical = true;
  // Points above a horizontal plane count only inside its inliers' convex hull grown by this
  // margin (metres). Default 0.03.
  double hull_margin = 0.03;
  // Horizontal planes seen at a grazing angle (a far counter top) are found by the height of
  // cells whose viewing ray lies within this angle of the horizontal, since their normals and
  // depth continuity fail. Default 15°, [0, 45]; 0 disables.
  double grazing_angle_deg = 15.0;
  // Large flat faces of objects are no supports. A horizontal plane less than this above a
  // larger horizontal support, over its hull, is the top of something standing on it (a
  // keyboard, a cutting board); a vertical plane that lies wholly between a larger horizontal
  // support and max_height above it, its centre well inside the support's hull, is the front
  // of one (a monitor's screen). Their cells become foreground. Default 0.1 m, [0, 1]; 0 keeps
  // every plane. Shelves lie further apart; a wall meets its floor or counter at the hull's edge.
  double min_support_spacing = 0.1;

  absl::Status Validate() const;
};
void to_json(nlohmann::json& j, const PlaneSearchOptions& o);
void from_json(const nlohmann::json& j, PlaneSearchOptions& o);

class CandidateGenerator {
 public:
  virtual ~CandidateGenerator() = default;
  virtual std::string_view name() const = 0;
  // The candidates of one frame, ids (context.frame_id << 12) | k in raster order of their
  // first pixel. INVALID_ARGUMENT names the frame (its `source`) when the images are missing,
  // of the wrong type, or do not match the intrinsics.
  virtual absl::StatusOr<std::vector<Candidate>> Generate(const Frame& frame,
                                                          const CameraIntrinsics& intrinsics,
                                                          const FrameContext& context) const = 0;
};

// "planes": support planes, then the segments between the planes and max_height above them.
class PlaneCandidateGenerator : public CandidateGenerator {
 public:
  static constexpr std::string_view kName = "planes";
  static constexpr std::string_view kDescription =
      "segments 0-0.5 m above horizontal and vertical support planes (tables, floors, walls)";
  struct Options {
    SegmentationOptions segmentation;
    PlaneSearchOptions planes;
    // Points higher than this above every support plane are no candidates, metres. Default
    // 0.5 (the paper's 50 cm), > 0.
    double max_height = 0.5;
    // In front of a vertical support (a wall, a pin board) points count up to this distance,
    // metres, where their surface faces out from it (within 60°): what hangs on a wall is thin
    // and faces the room, and what stands near one has a floor, a table or a shelf below it.
    // Default 0.08 (the simulated offices: 0.08 and 0.15 against the 0.5 of max_height,
    // BENCHMARKS.md "Session 12"), > 0.
    double max_height_vertical = 0.08;
    // Join the inside of an open container (a pot, a mug) to its outer wall, which the depth
    // jump at the near rim cuts apart (internal::JoinContainerInsides). Default true.
    bool join_container_insides = true;
    // Split a segment that is two parallel flat layers, the back one not enclosed by the front
    // (internal::SplitStackedLayers): a notepad on a pin board whose plane the search missed.
    // Default true.
    bool split_stacked_layers = true;
    // Drop a segment whose surface runs on, without a depth jump or a concave crease, into
    // structure higher than itself: into cells beyond max_height over a horizontal support
    // whose surface rises at least min_cut_rise further (the foot of something taller than any
    // object: a wall beside a door, a bookcase's or a desk's side panel, a person), or up into a
    // horizontal support above it (a shelf's side panel under the board above). At least
    // min_cut_edges cell edges must cross. Defaults 3 (one or two can be noise), >= 0, 0 keeps
    // every segment; and 0.1 m (the top of a box whose own shelf went unseen, which reaches a
    // few centimetres beyond the limit of the shelf below, stays), >= 0.
    int min_cut_edges = 3;
    double min_cut_rise = 0.1;
    absl::Status Validate() const;
  };
  static absl::StatusOr<std::unique_ptr<CandidateGenerator>> Create(const Options& options);

  explicit PlaneCandidateGenerator(const Options& options) : options_(options) {}
  std::string_view name() const override { return kName; }
  absl::StatusOr<std::vector<Candidate>> Generate(const Frame& frame,
                                                  const CameraIntrinsics& intrinsics,
                                                  const FrameContext& context) const override;

 private:
  Options options_;
};
void to_json(nlohmann::json& j, const PlaneCandidateGenerator::Options& o);
void from_json(const nlohmann::json& j, PlaneCandidateGenerator::Options& o);

// "depth_segments": no plane model. Depth-continuous cells split at concave creases and by
// colour; segments that are too large (floors, walls, table tops) are dropped by the size
// filters. Candidates carry no support planes.
class DepthSegmentGenerator : public CandidateGenerator {
 public:
  static constexpr std::string_view kName = "depth_segments";
  static constexpr std::string_view kDescription =
      "depth-continuous convex colour segments, no plane model (scenes without supports)";
  struct Options {
    // As SegmentationOptions, except that with no plane to remove the huge-segment filters do
    // the work: max_extent 0.6 m and max_pixels_fraction 0.2 by default (table tops, floors and
    // walls are larger; objects to grasp are not).
    SegmentationOptions segmentation = [] {
      SegmentationOptions o;
      o.max_extent = 0.6;
      o.max_pixels_fraction = 0.2;
      return o;
    }();
    // Cells farther than this are ignored, metres. Default 3.0 (beyond, Kinect depth is too
    // coarse to separate objects); 0 disables.
    double max_depth = 3.0;
    absl::Status Validate() const;
  };
  static absl::StatusOr<std::unique_ptr<CandidateGenerator>> Create(const Options& options);

  explicit DepthSegmentGenerator(const Options& options) : options_(options) {}
  std::string_view name() const override { return kName; }
  absl::StatusOr<std::vector<Candidate>> Generate(const Frame& frame,
                                                  const CameraIntrinsics& intrinsics,
                                                  const FrameContext& context) const override;

 private:
  Options options_;
};
void to_json(nlohmann::json& j, const DepthSegmentGenerator::Options& o);
void from_json(const nlohmann::json& j, DepthSegmentGenerator::Options& o);

// Makes a generator from its options (JSON object; null or {} means the defaults; a partial
// object overrides only the fields it names).
using CandidateGeneratorFactory = std::function<absl::StatusOr<std::unique_ptr<CandidateGenerator>>(
    const nlohmann::json& options)>;

struct CandidateGeneratorInfo {
  std::string name;
  std::string description;
  nlohmann::json default_options;  // for --print-config
  CandidateGeneratorFactory factory;
};

// Generator name -> factory. Adding a generator is one class (kName, kDescription, Options with
// Validate and to_json/from_json, static Create) and one Add<> line in RegisterBuiltin.
class CandidateGeneratorRegistry {
 public:
  static constexpr std::string_view kDefaultGenerator = "planes";

  // The registry with every built-in generator. Built once, then read-only.
  static const CandidateGeneratorRegistry& Builtin();

  absl::Status Register(CandidateGeneratorInfo info);
  template <typename G>
  void Add();

  const CandidateGeneratorInfo* Find(std::string_view name) const;
  std::vector<const CandidateGeneratorInfo*> Generators() const;  // sorted by name
  std::string NameList() const;                                   // "a, b"
  // NOT_FOUND lists the known names; INVALID_ARGUMENT names the generator and the bad option.
  absl::StatusOr<std::unique_ptr<CandidateGenerator>> Create(
      std::string_view name, const nlohmann::json& options = nullptr) const;

 private:
  std::map<std::string, CandidateGeneratorInfo, std::less<>> generators_;
};

namespace internal {
// Parses options of generator `name`: defaults merged with `patch`, then Validate.
template <typename Options>
absl::StatusOr<Options> ParseGeneratorOptions(std::string_view name, const nlohmann::json& patch);
}  // namespace internal

template <typename G>
void CandidateGeneratorRegistry::Add() {
  CandidateGeneratorInfo info;
  info.name = std::string(G::kName);
  info.description = std::string(G::kDescription);
  info.default_options = typename G::Options{};
  info.factory = [](const nlohmann::json& j)
      -> absl::StatusOr<std::unique_ptr<CandidateGenerator>> {
    absl::StatusOr<typename G::Options> options =
        internal::ParseGeneratorOptions<typename G::Options>(G::kName, j);
    if (!options.ok()) return options.status();
    return G::Create(*options);
  };
  // Registering a built-in twice is a programming error, caught by the registry tests.
  (void)Register(std::move(info));
}

namespace internal {
template <typename Options>
absl::StatusOr<Options> ParseGeneratorOptions(std::string_view name, const nlohmann::json& patch) {
  Options options;
  if (!patch.is_null()) {
    if (!patch.is_object()) {
      return absl::InvalidArgumentError("options of candidate generator '" + std::string(name) +
                                        "' must be a JSON object, got " + patch.dump());
    }
    try {
      nlohmann::json merged = options;
      merged.merge_patch(patch);
      options = merged.get<Options>();
    } catch (const nlohmann::json::exception& e) {
      return absl::InvalidArgumentError("options of candidate generator '" + std::string(name) +
                                        "': " + e.what());
    }
  }
  if (absl::Status s = options.Validate(); !s.ok()) {
    return absl::InvalidArgumentError("options of candidate generator '" + std::string(name) +
                                      "': " + std::string(s.message()));
  }
  return options;
}
}  // namespace internal

}  // namespace lrod::discovery
