#include "discovery/candidate_generator.h"

#include <cmath>
#include <initializer_list>
#include <limits>

#include <opencv2/core.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/status_macros.h"
#include "discovery/rgbd_cells.h"

namespace lrod::discovery {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// What hangs on a wall faces the room (a calendar, a clock, a notepad): a cell close in front
// of a vertical support is foreground only when its normal lies within 60° of the support's,
// or it has none. A surface that leaves the wall sideways is part of the furniture: the top
// of a shelf board running into a bookcase's side panel, the board's front edge (BENCHMARKS.md
// "Session 14").
constexpr float kMinWallFacingCos = 0.5f;  // cos 60°

bool FacesOutFrom(const internal::CellGrid& grid, int cell, const SupportPlane& wall) {
  return !grid.HasNormal(cell) || std::abs(grid.normals[cell].dot(wall.normal)) >= kMinWallFacingCos;
}

// Config files are written by hand: a misspelt key must not pass silently as a default.
void RejectUnknownKeys(const nlohmann::json& j, std::initializer_list<const char*> known,
                       std::string_view what) {
  if (!j.is_object()) {
    throw nlohmann::json::type_error::create(
        302, std::string(what) + " must be a JSON object, got " + j.dump(), &j);
  }
  for (const auto& [key, value] : j.items()) {
    bool found = false;
    for (const char* k : known) found = found || key == k;
    if (!found) {
      throw nlohmann::json::other_error::create(
          501, absl::StrCat(std::string(what), " has no option '", key, "'"), &j);
    }
  }
}

absl::Status Positive(double value, std::string_view field) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    return absl::InvalidArgumentError(absl::StrCat(std::string(field), " must be > 0, got ", value));
  }
  return absl::OkStatus();
}

absl::Status InRange(double value, double lo, double hi, std::string_view field) {
  if (!(value >= lo && value <= hi)) {
    return absl::InvalidArgumentError(
        absl::StrCat(std::string(field), " must lie in [", lo, ", ", hi, "], got ", value));
  }
  return absl::OkStatus();
}

internal::AssemblyOptions AssemblyFrom(const SegmentationOptions& s, double tol_abs,
                                       double tol_m2, double tol_front_m2) {
  internal::AssemblyOptions a;
  a.min_pixels = s.min_pixels;
  a.max_pixels_fraction = s.max_pixels_fraction;
  a.max_extent = static_cast<float>(s.max_extent);
  a.min_core_fraction = static_cast<float>(s.min_core_fraction);
  a.min_object_extent = static_cast<float>(s.min_object_extent);
  a.max_object_extent = static_cast<float>(s.max_object_extent);
  a.plane_tolerance_abs = static_cast<float>(tol_abs);
  a.plane_tolerance_per_m2 = static_cast<float>(tol_m2);
  a.plane_tolerance_front_per_m2 = static_cast<float>(tol_front_m2);
  a.concave_angle_rad = static_cast<float>(s.concave_angle_deg * kDegToRad);
  return a;
}

}  // namespace

// ---- SegmentationOptions ---------------------------------------------------------------------

absl::Status SegmentationOptions::Validate() const {
  LROD_RETURN_IF_ERROR(InRange(step, 1, 16, "segmentation.step"));
  LROD_RETURN_IF_ERROR(InRange(depth_noise, 0.0, 1.0, "segmentation.depth_noise"));
  LROD_RETURN_IF_ERROR(InRange(depth_step_ratio, 0.0, 1.0, "segmentation.depth_step_ratio"));
  if (depth_noise == 0.0 && depth_step_ratio == 0.0) {
    return absl::InvalidArgumentError(
        "segmentation.depth_noise and segmentation.depth_step_ratio are both 0: no two cells "
        "would ever be connected");
  }
  LROD_RETURN_IF_ERROR(InRange(normal_radius_px, 1, 32, "segmentation.normal_radius_px"));
  if (!(concave_angle_deg > 0.0 && concave_angle_deg <= 180.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("segmentation.concave_angle_deg must lie in (0, 180], got ", concave_angle_deg));
  }
  LROD_RETURN_IF_ERROR(InRange(color_scale, 0.0, 1e6, "segmentation.color_scale"));
  LROD_RETURN_IF_ERROR(InRange(lightness_weight, 0.0, 1.0, "segmentation.lightness_weight"));
  LROD_RETURN_IF_ERROR(InRange(min_region_cells, 1, 1 << 20, "segmentation.min_region_cells"));
  LROD_RETURN_IF_ERROR(
      InRange(color_split_distance, 0.0, 1e3, "segmentation.color_split_distance"));
  LROD_RETURN_IF_ERROR(
      InRange(min_object_separation, 0.0, 1.0, "segmentation.min_object_separation"));
  LROD_RETURN_IF_ERROR(InRange(min_pixels, 1, 1 << 30, "segmentation.min_pixels"));
  if (!(max_pixels_fraction > 0.0 && max_pixels_fraction <= 1.0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "segmentation.max_pixels_fraction must lie in (0, 1], got ", max_pixels_fraction));
  }
  LROD_RETURN_IF_ERROR(InRange(max_extent, 0.0, 1e3, "segmentation.max_extent"));
  LROD_RETURN_IF_ERROR(InRange(min_core_fraction, 0.0, 1.0, "segmentation.min_core_fraction"));
  LROD_RETURN_IF_ERROR(Positive(min_object_extent, "segmentation.min_object_extent"));
  LROD_RETURN_IF_ERROR(Positive(max_object_extent, "segmentation.max_object_extent"));
  if (min_object_extent > max_object_extent) {
    return absl::InvalidArgumentError(absl::StrCat(
        "segmentation.min_object_extent (", min_object_extent,
        ") must not exceed segmentation.max_object_extent (", max_object_extent, ")"));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const SegmentationOptions& o) {
  j = {{"step", o.step},
       {"depth_noise", o.depth_noise},
       {"depth_step_ratio", o.depth_step_ratio},
       {"normal_radius_px", o.normal_radius_px},
       {"concave_angle_deg", o.concave_angle_deg},
       {"color_scale", o.color_scale},
       {"lightness_weight", o.lightness_weight},
       {"min_region_cells", o.min_region_cells},
       {"color_split_distance", o.color_split_distance},
       {"min_object_separation", o.min_object_separation},
       {"min_pixels", o.min_pixels},
       {"max_pixels_fraction", o.max_pixels_fraction},
       {"max_extent", o.max_extent},
       {"min_core_fraction", o.min_core_fraction},
       {"min_object_extent", o.min_object_extent},
       {"max_object_extent", o.max_object_extent}};
}

void from_json(const nlohmann::json& j, SegmentationOptions& o) {
  RejectUnknownKeys(j,
                    {"step", "depth_noise", "depth_step_ratio", "normal_radius_px",
                     "concave_angle_deg", "color_scale", "lightness_weight", "min_region_cells",
                     "color_split_distance", "min_object_separation",
                     "min_pixels", "max_pixels_fraction", "max_extent", "min_core_fraction", "min_object_extent",
                     "max_object_extent"},
                    "segmentation");
  o.step = j.value("step", o.step);
  o.depth_noise = j.value("depth_noise", o.depth_noise);
  o.depth_step_ratio = j.value("depth_step_ratio", o.depth_step_ratio);
  o.normal_radius_px = j.value("normal_radius_px", o.normal_radius_px);
  o.concave_angle_deg = j.value("concave_angle_deg", o.concave_angle_deg);
  o.color_scale = j.value("color_scale", o.color_scale);
  o.lightness_weight = j.value("lightness_weight", o.lightness_weight);
  o.min_region_cells = j.value("min_region_cells", o.min_region_cells);
  o.color_split_distance = j.value("color_split_distance", o.color_split_distance);
  o.min_object_separation = j.value("min_object_separation", o.min_object_separation);
  o.min_pixels = j.value("min_pixels", o.min_pixels);
  o.max_pixels_fraction = j.value("max_pixels_fraction", o.max_pixels_fraction);
  o.max_extent = j.value("max_extent", o.max_extent);
  o.min_core_fraction = j.value("min_core_fraction", o.min_core_fraction);
  o.min_object_extent = j.value("min_object_extent", o.min_object_extent);
  o.max_object_extent = j.value("max_object_extent", o.max_object_extent);
}

// ---- PlaneSearchOptions ----------------------------------------------------------------------

absl::Status PlaneSearchOptions::Validate() const {
  if (!(smooth_angle_deg > 0.0 && smooth_angle_deg <= 45.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("planes.smooth_angle_deg must lie in (0, 45], got ", smooth_angle_deg));
  }
  LROD_RETURN_IF_ERROR(Positive(inlier_distance, "planes.inlier_distance"));
  LROD_RETURN_IF_ERROR(InRange(inlier_distance_per_m2, 0.0, 1.0, "planes.inlier_distance_per_m2"));
  LROD_RETURN_IF_ERROR(InRange(vertical_front_distance_per_m2, 0.0, 1.0,
                               "planes.vertical_front_distance_per_m2"));
  LROD_RETURN_IF_ERROR(Positive(min_plane_area, "planes.min_plane_area"));
  LROD_RETURN_IF_ERROR(InRange(min_plane_cells, 3, 1 << 24, "planes.min_plane_cells"));
  if (world_up.has_value()) {
    const auto& u = *world_up;
    if (!(std::isfinite(u[0]) && std::isfinite(u[1]) && std::isfinite(u[2])) ||
        u[0] * u[0] + u[1] * u[1] + u[2] * u[2] < 1e-12) {
      return absl::InvalidArgumentError("planes.world_up must be a finite non-zero vector");
    }
  }
  const auto& h = camera_up_hint;
  if (!(std::isfinite(h[0]) && std::isfinite(h[1]) && std::isfinite(h[2])) ||
      h[0] * h[0] + h[1] * h[1] + h[2] * h[2] < 1e-12) {
    return absl::InvalidArgumentError("planes.camera_up_hint must be a finite non-zero vector");
  }
  LROD_RETURN_IF_ERROR(InRange(max_camera_tilt_deg, 0.0, 90.0, "planes.max_camera_tilt_deg"));
  if (!(orientation_tolerance_deg > 0.0 && orientation_tolerance_deg <= 45.0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "planes.orientation_tolerance_deg must lie in (0, 45], got ", orientation_tolerance_deg));
  }
  LROD_RETURN_IF_ERROR(InRange(hull_margin, 0.0, 10.0, "planes.hull_margin"));
  LROD_RETURN_IF_ERROR(InRange(grazing_angle_deg, 0.0, 45.0, "planes.grazing_angle_deg"));
  LROD_RETURN_IF_ERROR(InRange(min_support_spacing, 0.0, 1.0, "planes.min_support_spacing"));
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const PlaneSearchOptions& o) {
  j = {{"smooth_angle_deg", o.smooth_angle_deg},
       {"inlier_distance", o.inlier_distance},
       {"inlier_distance_per_m2", o.inlier_distance_per_m2},
       {"vertical_front_distance_per_m2", o.vertical_front_distance_per_m2},
       {"min_plane_area", o.min_plane_area},
       {"min_plane_cells", o.min_plane_cells},
       {"world_up", o.world_up.has_value() ? nlohmann::json(*o.world_up) : nlohmann::json(nullptr)},
       {"camera_up_hint", o.camera_up_hint},
       {"max_camera_tilt_deg", o.max_camera_tilt_deg},
       {"orientation_tolerance_deg", o.orientation_tolerance_deg},
       {"find_vertical", o.find_vertical},
       {"hull_margin", o.hull_margin},
       {"grazing_angle_deg", o.grazing_angle_deg},
       {"min_support_spacing", o.min_support_spacing}};
}

void from_json(const nlohmann::json& j, PlaneSearchOptions& o) {
  RejectUnknownKeys(j,
                    {"smooth_angle_deg", "inlier_distance", "inlier_distance_per_m2",
                     "vertical_front_distance_per_m2", "min_plane_area", "min_plane_cells",
                     "world_up", "camera_up_hint", "max_camera_tilt_deg",
                     "orientation_tolerance_deg", "find_vertical", "hull_margin",
                     "grazing_angle_deg", "min_support_spacing"},
                    "planes");
  o.smooth_angle_deg = j.value("smooth_angle_deg", o.smooth_angle_deg);
  o.inlier_distance = j.value("inlier_distance", o.inlier_distance);
  o.inlier_distance_per_m2 = j.value("inlier_distance_per_m2", o.inlier_distance_per_m2);
  o.vertical_front_distance_per_m2 =
      j.value("vertical_front_distance_per_m2", o.vertical_front_distance_per_m2);
  o.min_plane_area = j.value("min_plane_area", o.min_plane_area);
  o.min_plane_cells = j.value("min_plane_cells", o.min_plane_cells);
  if (j.contains("world_up")) {
    const nlohmann::json& up = j.at("world_up");
    if (up.is_null()) {
      o.world_up.reset();
    } else {
      o.world_up = up.get<std::array<double, 3>>();
    }
  }
  o.camera_up_hint = j.value("camera_up_hint", o.camera_up_hint);
  o.max_camera_tilt_deg = j.value("max_camera_tilt_deg", o.max_camera_tilt_deg);
  o.orientation_tolerance_deg = j.value("orientation_tolerance_deg", o.orientation_tolerance_deg);
  o.find_vertical = j.value("find_vertical", o.find_vertical);
  o.hull_margin = j.value("hull_margin", o.hull_margin);
  o.grazing_angle_deg = j.value("grazing_angle_deg", o.grazing_angle_deg);
  o.min_support_spacing = j.value("min_support_spacing", o.min_support_spacing);
}

// ---- PlaneCandidateGenerator -----------------------------------------------------------------

absl::Status PlaneCandidateGenerator::Options::Validate() const {
  LROD_RETURN_IF_ERROR(segmentation.Validate());
  LROD_RETURN_IF_ERROR(planes.Validate());
  LROD_RETURN_IF_ERROR(InRange(max_height, 1e-3, 100.0, "max_height"));
  LROD_RETURN_IF_ERROR(InRange(max_height_vertical, 1e-3, 100.0, "max_height_vertical"));
  LROD_RETURN_IF_ERROR(InRange(min_cut_edges, 0, 1e6, "min_cut_edges"));
  LROD_RETURN_IF_ERROR(InRange(min_cut_rise, 0.0, 100.0, "min_cut_rise"));
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const PlaneCandidateGenerator::Options& o) {
  j = {{"segmentation", o.segmentation},
       {"planes", o.planes},
       {"max_height", o.max_height},
       {"max_height_vertical", o.max_height_vertical},
       {"join_container_insides", o.join_container_insides},
       {"split_stacked_layers", o.split_stacked_layers},
       {"min_cut_edges", o.min_cut_edges},
       {"min_cut_rise", o.min_cut_rise}};
}

void from_json(const nlohmann::json& j, PlaneCandidateGenerator::Options& o) {
  RejectUnknownKeys(j,
                    {"segmentation", "planes", "max_height", "max_height_vertical",
                     "join_container_insides", "split_stacked_layers", "min_cut_edges",
                     "min_cut_rise"},
                    "planes generator options");
  if (j.contains("segmentation")) from_json(j.at("segmentation"), o.segmentation);
  if (j.contains("planes")) from_json(j.at("planes"), o.planes);
  o.max_height = j.value("max_height", o.max_height);
  o.max_height_vertical = j.value("max_height_vertical", o.max_height_vertical);
  o.join_container_insides = j.value("join_container_insides", o.join_container_insides);
  o.split_stacked_layers = j.value("split_stacked_layers", o.split_stacked_layers);
  o.min_cut_edges = j.value("min_cut_edges", o.min_cut_edges);
  o.min_cut_rise = j.value("min_cut_rise", o.min_cut_rise);
}

absl::StatusOr<std::unique_ptr<CandidateGenerator>> PlaneCandidateGenerator::Create(
    const Options& options) {
  LROD_RETURN_IF_ERROR(options.Validate());
  return std::make_unique<PlaneCandidateGenerator>(options);
}

absl::StatusOr<std::vector<Candidate>> PlaneCandidateGenerator::Generate(
    const Frame& frame, const CameraIntrinsics& intrinsics, const FrameContext& context) const {
  LROD_RETURN_IF_ERROR(internal::ValidateFrameInput(frame, intrinsics, context));
  try {
    const SegmentationOptions& seg = options_.segmentation;
    const PlaneSearchOptions& search = options_.planes;
    const internal::CellGrid grid = internal::BuildCellGrid(frame, intrinsics, seg);

    Eigen::Vector3f up = Eigen::Vector3f::Zero();
    if (frame.pose.has_value() && search.world_up.has_value()) {
      const Eigen::Vector3d world_up((*search.world_up)[0], (*search.world_up)[1],
                                     (*search.world_up)[2]);
      up = (frame.pose->rotation().transpose() * world_up.normalized()).cast<float>();
    }
    std::vector<internal::DetectedPlane> planes = internal::DetectSupportPlanes(grid, search, up);
    internal::DropFacesOfObjects(grid, planes, static_cast<float>(search.min_support_spacing),
                                 static_cast<float>(options_.max_height),
                                 static_cast<float>(search.inlier_distance));

    // Each cell: on a plane, between a plane and max_height above it (inside a horizontal
    // plane's hull; max_height_vertical in front of a vertical one), or neither; and whether it
    // lies beyond the height limit over a horizontal plane's hull (`rise`: by how much).
    const int n = grid.size();
    const float tol_abs = static_cast<float>(search.inlier_distance);
    const float tol_m2 = static_cast<float>(search.inlier_distance_per_m2);
    const float tol_front_m2 = static_cast<float>(search.vertical_front_distance_per_m2);
    const float margin = static_cast<float>(search.hull_margin);
    const float max_height = static_cast<float>(options_.max_height);
    const float max_height_vertical = static_cast<float>(options_.max_height_vertical);
    std::vector<internal::CellKind> kind(n, internal::CellKind::kInvalid);
    std::vector<uint8_t> mask(n, 0);
    std::vector<float> rise(n, 0.0f);
    std::vector<int> plane_of(n, -1);
    for (int c = 0; c < n; ++c) {
      if (!grid.Valid(c)) continue;
      const Eigen::Vector3f& p = grid.points[c];
      const float tolerance = internal::PlaneTolerance(tol_abs, tol_m2, p.z());
      const float front_tolerance = internal::PlaneTolerance(tol_abs, tol_front_m2, p.z());
      bool on_plane = false;
      bool above = false;
      float beyond_limit = std::numeric_limits<float>::infinity();  // least, over the hulls
      for (size_t k = 0; k < planes.size(); ++k) {
        const internal::DetectedPlane& plane = planes[k];
        const float h = plane.plane.HeightOf(p);
        // In front of a vertical plane the tighter tolerance (a calendar on a board).
        if (std::abs(h) < (plane.plane.vertical && h > 0.0f ? front_tolerance : tolerance)) {
          if (plane.plane.vertical || plane.InsideHull(p, margin)) {
            on_plane = true;
            plane_of[c] = static_cast<int>(k);
            break;
          }
        } else if (h > 0.0f && h <= (plane.plane.vertical ? max_height_vertical : max_height) && !above) {
          if (plane.plane.vertical) {
            above = FacesOutFrom(grid, c, plane.plane);
          } else {
            above = plane.InsideHull(p, margin);
          }
        } else if (h > max_height && h - max_height < beyond_limit && !plane.plane.vertical &&
                   plane.InsideHull(p, margin)) {
          beyond_limit = h - max_height;
        }
      }
      kind[c] = on_plane ? internal::CellKind::kPlane : internal::CellKind::kFree;
      mask[c] = above && !on_plane;
      if (!above && !on_plane && std::isfinite(beyond_limit)) rise[c] = beyond_limit;
    }
    std::vector<int32_t> labels;
    int segments = internal::SegmentCells(grid, mask, kind, seg, labels);
    if (options_.join_container_insides) {
      // Up is the normal of the horizontal supports (DetectSupportPlanes); none, no joining.
      for (const internal::DetectedPlane& plane : planes) {
        if (plane.plane.vertical) continue;
        segments = internal::JoinContainerInsides(grid, plane.plane.normal, labels, segments);
        break;
      }
    }
    std::vector<int32_t> stacked;
    if (options_.split_stacked_layers) {
      segments =
          internal::SplitStackedLayers(grid, seg, plane_of, planes, labels, segments, stacked);
    }
    segments = internal::DropSegmentsRunningIntoStructure(
        grid, rise, plane_of, planes, tol_abs, tol_m2, options_.min_cut_edges,
        static_cast<float>(options_.min_cut_rise),
        static_cast<float>(std::cos(seg.concave_angle_deg * kDegToRad)), labels, segments);
    std::vector<SupportPlane> supports;
    supports.reserve(planes.size());
    for (const internal::DetectedPlane& plane : planes) supports.push_back(plane.plane);
    return internal::AssembleCandidates(frame, intrinsics, context, grid, labels, segments, kind,
                                        supports, AssemblyFrom(seg, tol_abs, tol_m2, tol_front_m2),
                                        stacked.empty() ? nullptr : &stacked);
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("candidate generator 'planes': OpenCV: ", e.what()));
  }
}

// ---- DepthSegmentGenerator -------------------------------------------------------------------

absl::Status DepthSegmentGenerator::Options::Validate() const {
  LROD_RETURN_IF_ERROR(segmentation.Validate());
  LROD_RETURN_IF_ERROR(InRange(max_depth, 0.0, 100.0, "max_depth"));
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const DepthSegmentGenerator::Options& o) {
  j = {{"segmentation", o.segmentation}, {"max_depth", o.max_depth}};
}

void from_json(const nlohmann::json& j, DepthSegmentGenerator::Options& o) {
  RejectUnknownKeys(j, {"segmentation", "max_depth"}, "depth_segments generator options");
  if (j.contains("segmentation")) from_json(j.at("segmentation"), o.segmentation);
  o.max_depth = j.value("max_depth", o.max_depth);
}

absl::StatusOr<std::unique_ptr<CandidateGenerator>> DepthSegmentGenerator::Create(
    const Options& options) {
  LROD_RETURN_IF_ERROR(options.Validate());
  return std::make_unique<DepthSegmentGenerator>(options);
}

absl::StatusOr<std::vector<Candidate>> DepthSegmentGenerator::Generate(
    const Frame& frame, const CameraIntrinsics& intrinsics, const FrameContext& context) const {
  LROD_RETURN_IF_ERROR(internal::ValidateFrameInput(frame, intrinsics, context));
  try {
    const SegmentationOptions& seg = options_.segmentation;
    const internal::CellGrid grid = internal::BuildCellGrid(frame, intrinsics, seg);
    const int n = grid.size();
    const float max_depth = options_.max_depth > 0.0 ? static_cast<float>(options_.max_depth)
                                                     : std::numeric_limits<float>::infinity();
    std::vector<internal::CellKind> kind(n, internal::CellKind::kInvalid);
    std::vector<uint8_t> mask(n, 0);
    for (int c = 0; c < n; ++c) {
      if (!grid.Valid(c) || grid.points[c].z() > max_depth) continue;
      kind[c] = internal::CellKind::kFree;
      mask[c] = 1;
    }
    std::vector<int32_t> labels;
    const int segments = internal::SegmentCells(grid, mask, kind, seg, labels);
    return internal::AssembleCandidates(frame, intrinsics, context, grid, labels, segments, kind,
                                        {}, AssemblyFrom(seg, 0.0, 0.0, 0.0));
  } catch (const cv::Exception& e) {
    return absl::InternalError(
        absl::StrCat("candidate generator 'depth_segments': OpenCV: ", e.what()));
  }
}

// ---- Registry --------------------------------------------------------------------------------

const CandidateGeneratorRegistry& CandidateGeneratorRegistry::Builtin() {
  static const CandidateGeneratorRegistry* registry = [] {
    auto* r = new CandidateGeneratorRegistry();
    r->Add<PlaneCandidateGenerator>();
    r->Add<DepthSegmentGenerator>();
    return r;
  }();
  return *registry;
}

absl::Status CandidateGeneratorRegistry::Register(CandidateGeneratorInfo info) {
  if (info.name.empty()) return absl::InvalidArgumentError("candidate generator name is empty");
  if (!info.factory) {
    return absl::InvalidArgumentError(
        absl::StrCat("candidate generator '", info.name, "' has no factory"));
  }
  if (generators_.count(info.name)) {
    return absl::AlreadyExistsError(
        absl::StrCat("candidate generator '", info.name, "' is already registered"));
  }
  std::string name = info.name;
  generators_.emplace(std::move(name), std::move(info));
  return absl::OkStatus();
}

const CandidateGeneratorInfo* CandidateGeneratorRegistry::Find(std::string_view name) const {
  auto it = generators_.find(name);
  return it == generators_.end() ? nullptr : &it->second;
}

std::vector<const CandidateGeneratorInfo*> CandidateGeneratorRegistry::Generators() const {
  std::vector<const CandidateGeneratorInfo*> out;
  for (const auto& [name, info] : generators_) out.push_back(&info);
  return out;
}

std::string CandidateGeneratorRegistry::NameList() const {
  std::vector<std::string> names;
  for (const auto& [name, info] : generators_) names.push_back(name);
  return absl::StrJoin(names, ", ");
}

absl::StatusOr<std::unique_ptr<CandidateGenerator>> CandidateGeneratorRegistry::Create(
    std::string_view name, const nlohmann::json& options) const {
  const CandidateGeneratorInfo* info = Find(name);
  if (info == nullptr) {
    return absl::NotFoundError(absl::StrCat("unknown candidate generator '", std::string(name),
                                            "' (known: ", NameList(), ")"));
  }
  return info->factory(options);
}

}  // namespace lrod::discovery
