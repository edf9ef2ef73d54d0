#include "discovery/candidate_generator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "discovery/features.h"

namespace lrod::discovery {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = 3.14159265358979323846;

// A tabletop rendered by ray casting, world frame z up (metres): a table top at z = 0.75
// against a wall at y = 1.3; on it two boxes touching side by side with coplanar front faces,
// red (0.12 x 0.10 x 0.20 tall) and blue (0.10 cube) -- only colour tells them apart -- and a
// green ball (0.06 radius). Lambertian shading, +-0.5 mm depth noise. The camera stands at
// (0, -0.5, 1.45) and looks down about 40° at (0, 0.35, 0.75).
enum ObjectId : uint16_t {
  kNothing = 0, kTable = 1, kWall = 2, kRedBox = 3, kBlueBox = 4, kBall = 5, kKeyboard = 6, kMonitor = 7
};

constexpr double kTableHeight = 0.75;
constexpr double kWallY = 1.3;

struct Box {
  Eigen::Vector3d lo;
  Eigen::Vector3d hi;
  ObjectId id;
  Eigen::Vector3d rgb;  // 0-255
};

struct RenderedScene {
  Frame frame;
  CameraIntrinsics intrinsics;
  std::vector<uint16_t> truth;  // object id per pixel
  Eigen::Isometry3d pose;       // camera-to-world
};

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d forward = (target - eye).normalized();       // camera z
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();  // x
  const Eigen::Vector3d down = forward.cross(right);                 // y
  Eigen::Matrix3d rotation;
  rotation << right, down, forward;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = eye;
  return pose;
}

// Small deterministic depth noise, +-0.5 mm, from the pixel index.
double Noise(uint32_t i) {
  uint32_t h = i * 2654435761u;
  h ^= h >> 15;
  h *= 2246822519u;
  h ^= h >> 13;
  return (static_cast<double>(h % 1001) / 1000.0 - 0.5) * 0.001;
}

// The table (kTableHeight, |x| <= 0.8, -0.3 <= y <= kWallY), the wall behind it, two boxes and
// a ball on it, seen from `eye` looking at `target`. With a `cove_radius`, a quarter cylinder of
// that radius joins the table to the wall (part of the table in `truth`). `more_boxes` are
// added as they are.
RenderedScene RenderTabletop(bool with_objects = true, const Eigen::Vector3d& eye_at = {0.0, -0.5, 1.45},
                             const Eigen::Vector3d& target = {0.0, 0.35, kTableHeight},
                             double cove_radius = 0.0, const std::vector<Box>& more_boxes = {}) {
  RenderedScene scene;
  scene.intrinsics = CameraIntrinsics::KinectAt(640, 480);
  scene.pose = LookAt(eye_at, target);
  const int w = scene.intrinsics.width;
  const int h = scene.intrinsics.height;
  scene.frame.index = 3;
  scene.frame.timestamp = 12.5;
  scene.frame.source = "synthetic tabletop";
  scene.frame.pose = scene.pose;
  scene.frame.depth = cv::Mat(h, w, CV_32FC1, cv::Scalar(0));
  scene.frame.color = cv::Mat(h, w, CV_8UC3, cv::Scalar(0, 0, 0));
  scene.truth.assign(static_cast<size_t>(w) * h, kNothing);

  std::vector<Box> boxes = more_boxes;
  if (with_objects) {
    boxes.push_back({{-0.12, 0.25, kTableHeight}, {0.0, 0.35, kTableHeight + 0.20}, kRedBox, {200, 30, 30}});
    boxes.push_back({{0.0, 0.25, kTableHeight}, {0.10, 0.35, kTableHeight + 0.10}, kBlueBox, {30, 60, 200}});
  }
  const Eigen::Vector3d ball_centre(0.24, 0.32, kTableHeight + 0.06);
  const double ball_radius = 0.06;
  const Eigen::Vector3d light = Eigen::Vector3d(-1.0, -2.0, 3.0).normalized();
  const Eigen::Vector3d eye = scene.pose.translation();
  const Eigen::Matrix3d rotation = scene.pose.linear();
  // The cove's axis runs along x at (cove_y, cove_z); the table ends and the wall starts there.
  const double cove_y = kWallY - cove_radius;
  const double cove_z = kTableHeight + cove_radius;

  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      // Ray with camera-frame direction (x, y, 1): the hit's t is its depth.
      const Eigen::Vector3d dir_cam((u - scene.intrinsics.cx) / scene.intrinsics.fx,
                                    (v - scene.intrinsics.cy) / scene.intrinsics.fy, 1.0);
      const Eigen::Vector3d dir = rotation * dir_cam;
      double best_t = std::numeric_limits<double>::infinity();
      ObjectId best_id = kNothing;
      Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
      Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
      auto consider = [&](double t, ObjectId id, const Eigen::Vector3d& n, const Eigen::Vector3d& c) {
        if (t > 0.0 && t < best_t) {
          best_t = t;
          best_id = id;
          normal = n;
          rgb = c;
        }
      };
      if (std::abs(dir.z()) > 1e-9) {  // table top
        const double t = (kTableHeight - eye.z()) / dir.z();
        const Eigen::Vector3d p = eye + t * dir;
        if (std::abs(p.x()) <= 0.8 && p.y() >= -0.3 && p.y() <= cove_y) {
          consider(t, kTable, Eigen::Vector3d::UnitZ(), {205, 170, 125});
        }
      }
      if (std::abs(dir.y()) > 1e-9) {  // wall, facing the camera
        const double t = (kWallY - eye.y()) / dir.y();
        const Eigen::Vector3d p = eye + t * dir;
        if (std::abs(p.x()) <= 2.0 && p.z() >= cove_z && p.z() <= 2.5) {
          consider(t, kWall, -Eigen::Vector3d::UnitY(), {235, 235, 225});
        }
      }
      if (cove_radius > 0.0) {  // the concave side of the cylinder: where the ray leaves it
        const double ey = eye.y() - cove_y;
        const double ez = eye.z() - cove_z;
        const double a = dir.y() * dir.y() + dir.z() * dir.z();
        const double b = ey * dir.y() + ez * dir.z();
        const double disc = b * b - a * (ey * ey + ez * ez - cove_radius * cove_radius);
        if (a > 1e-12 && disc >= 0.0) {
          const double t = (-b + std::sqrt(disc)) / a;
          const Eigen::Vector3d p = eye + t * dir;
          if (std::abs(p.x()) <= 0.8 && p.y() >= cove_y && p.z() <= cove_z) {
            const Eigen::Vector3d inward(0.0, cove_y - p.y(), cove_z - p.z());
            consider(t, kTable, inward / cove_radius, {205, 170, 125});
          }
        }
      }
      for (const Box& box : boxes) {  // slab test
        double t_near = -std::numeric_limits<double>::infinity();
        double t_far = std::numeric_limits<double>::infinity();
        int axis = -1;
        double sign = 0.0;
        for (int k = 0; k < 3; ++k) {
          if (std::abs(dir(k)) < 1e-12) {
            if (eye(k) < box.lo(k) || eye(k) > box.hi(k)) t_near = std::numeric_limits<double>::infinity();
            continue;
          }
          double t0 = (box.lo(k) - eye(k)) / dir(k);
          double t1 = (box.hi(k) - eye(k)) / dir(k);
          double s = -1.0;
          if (t0 > t1) {
            std::swap(t0, t1);
            s = 1.0;
          }
          if (t0 > t_near) {
            t_near = t0;
            axis = k;
            sign = s;
          }
          t_far = std::min(t_far, t1);
        }
        if (axis >= 0 && t_near <= t_far) {
          Eigen::Vector3d n = Eigen::Vector3d::Zero();
          n(axis) = sign;
          consider(t_near, box.id, n, box.rgb);
        }
      }
      if (with_objects) {  // ball
        const Eigen::Vector3d oc = eye - ball_centre;
        const double b = oc.dot(dir);
        const double c = oc.squaredNorm() - ball_radius * ball_radius;
        const double a = dir.squaredNorm();
        const double disc = b * b - a * c;
        if (disc >= 0.0) {
          const double t = (-b - std::sqrt(disc)) / a;
          consider(t, kBall, (eye + t * dir - ball_centre).normalized(), {40, 170, 60});
        }
      }
      if (best_id == kNothing) continue;
      const uint32_t i = static_cast<uint32_t>(v) * w + u;
      const double shade = 0.6 + 0.4 * std::max(0.0, normal.dot(light));
      scene.frame.depth.at<float>(v, u) = static_cast<float>(best_t + Noise(i));
      scene.frame.color.at<cv::Vec3b>(v, u) =
          cv::Vec3b(static_cast<uint8_t>(rgb.z() * shade), static_cast<uint8_t>(rgb.y() * shade),
                    static_cast<uint8_t>(rgb.x() * shade));
      scene.truth[i] = best_id;
    }
  }
  return scene;
}

const RenderedScene& Tabletop() {
  static const RenderedScene* scene = new RenderedScene(RenderTabletop());
  return *scene;
}

std::unique_ptr<CandidateGenerator> MakeGenerator(std::string_view name,
                                                  const nlohmann::json& options = nullptr) {
  auto generator = CandidateGeneratorRegistry::Builtin().Create(name, options);
  EXPECT_TRUE(generator.ok()) << generator.status();
  return generator.ok() ? std::move(*generator) : nullptr;
}

// The majority object of a candidate and its share of the candidate's pixels.
std::pair<uint16_t, double> Majority(const Candidate& c, const std::vector<uint16_t>& truth) {
  std::map<uint16_t, int> hits;
  for (uint32_t px : c.pixels) ++hits[truth[px]];
  auto best = std::max_element(hits.begin(), hits.end(),
                               [](const auto& a, const auto& b) { return a.second < b.second; });
  return {best->first, static_cast<double>(best->second) / c.pixels.size()};
}

// The majority objects of the candidates, each expected pure (> 80% of its pixels on it).
std::set<uint16_t> ObjectsOfPureCandidates(const std::vector<Candidate>& candidates,
                                           const std::vector<uint16_t>& truth) {
  std::set<uint16_t> found;
  for (const Candidate& c : candidates) {
    const auto [id, share] = Majority(c, truth);
    EXPECT_GT(share, 0.8) << "candidate " << c.id << " of object " << id;
    found.insert(id);
  }
  return found;
}

int PixelsOf(const std::vector<uint16_t>& truth, uint16_t id) {
  return static_cast<int>(std::count(truth.begin(), truth.end(), id));
}

double AngleDeg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0f, 1.0f)) * 180.0 / kPi;
}

TEST(PlaneCandidateGenerator, FindsTheTableWithItsNormalAndHeight) {
  const RenderedScene& scene = Tabletop();
  auto generator = MakeGenerator("planes");
  ASSERT_NE(generator, nullptr);
  auto candidates = generator->Generate(scene.frame, scene.intrinsics, {5, 2, true});
  ASSERT_TRUE(candidates.ok()) << candidates.status();
  ASSERT_FALSE(candidates->empty());
  const std::vector<SupportPlane>& planes = candidates->front().support_planes;
  // The table (normal: world up seen from the camera; d: the camera's height above it) and
  // the wall (vertical, normal towards the camera).
  const Eigen::Vector3f up_camera =
      (scene.pose.linear().transpose() * Eigen::Vector3d::UnitZ()).cast<float>();
  const Eigen::Vector3f wall_camera =
      (scene.pose.linear().transpose() * -Eigen::Vector3d::UnitY()).cast<float>();
  const SupportPlane* table = nullptr;
  const SupportPlane* wall = nullptr;
  for (const SupportPlane& p : planes) {
    if (!p.vertical && AngleDeg(p.normal, up_camera) < 2.0) table = &p;
    if (p.vertical && AngleDeg(p.normal, wall_camera) < 2.0) wall = &p;
  }
  ASSERT_NE(table, nullptr) << "no horizontal plane with normal " << up_camera.transpose();
  EXPECT_NEAR(table->normal.norm(), 1.0f, 1e-5f);
  EXPECT_NEAR(table->d, 1.45 - kTableHeight, 0.005);
  EXPECT_GT(table->inliers, 50000u);
  ASSERT_NE(wall, nullptr);
  // The wall's distance along its normal: the camera is 1.8 m in front of it.
  EXPECT_NEAR(wall->d, kWallY - (-0.5), 0.01);
  EXPECT_EQ(planes.size(), 2u);
  // Every candidate lists the same planes.
  for (const Candidate& c : *candidates) EXPECT_EQ(c.support_planes.size(), planes.size());
}

// Seen from 2.2 m with the eye 15 cm above it (4° of grazing), the table's cell rows lie
// 25 cm apart in depth: no smooth region grows over it, and without the search by height the
// objects on it have no support. With it, the table is found at its height and the boxes come
// out as pure candidates.
TEST(PlaneCandidateGenerator, FindsATableSeenAtAGrazingAngleByItsHeight) {
  const RenderedScene scene = RenderTabletop(true, {0.0, -1.9, kTableHeight + 0.15}, {0.0, 0.3, kTableHeight + 0.05});
  const Eigen::Vector3f up_camera = (scene.pose.linear().transpose() * Eigen::Vector3d::UnitZ()).cast<float>();
  auto table_of = [&](const std::vector<Candidate>& candidates) -> std::optional<SupportPlane> {
    if (candidates.empty()) return std::nullopt;
    for (const SupportPlane& p : candidates.front().support_planes) {
      if (!p.vertical && AngleDeg(p.normal, up_camera) < 1.0) return p;
    }
    return std::nullopt;
  };
  const nlohmann::json up_from_pose = {{"planes", {{"world_up", {0.0, 0.0, 1.0}}}}};
  nlohmann::json without = up_from_pose;
  without["planes"]["grazing_angle_deg"] = 0.0;
  auto before = MakeGenerator("planes", without)->Generate(scene.frame, scene.intrinsics, {5, 2, true});
  ASSERT_TRUE(before.ok()) << before.status();
  EXPECT_FALSE(table_of(*before).has_value());
  for (const Candidate& c : *before) EXPECT_NE(Majority(c, scene.truth).first, kRedBox);

  auto after = MakeGenerator("planes", up_from_pose)->Generate(scene.frame, scene.intrinsics, {5, 2, true});
  ASSERT_TRUE(after.ok()) << after.status();
  const std::optional<SupportPlane> table = table_of(*after);
  ASSERT_TRUE(table.has_value());
  EXPECT_NEAR(table->d, 0.15, 0.01);
  const std::set<uint16_t> found = ObjectsOfPureCandidates(*after, scene.truth);
  EXPECT_TRUE(found.contains(kRedBox));
  EXPECT_TRUE(found.contains(kBlueBox));
}

// A rounded cove joins the table to the wall, so normals blend from up to the wall's across it
// and one smooth region holds both: no plane fits it. The table is still found, from the
// region's cells that face up, and the objects on it come out as pure candidates.
TEST(PlaneCandidateGenerator, FindsATableThatBendsIntoTheWallBehindIt) {
  const RenderedScene scene = RenderTabletop(true, {0.0, -0.5, 1.45}, {0.0, 0.8, 0.9}, 0.2);
  const Eigen::Vector3f up_camera = (scene.pose.linear().transpose() * Eigen::Vector3d::UnitZ()).cast<float>();
  auto generator = MakeGenerator("planes");
  ASSERT_NE(generator, nullptr);
  auto candidates = generator->Generate(scene.frame, scene.intrinsics, {5, 2, true});
  ASSERT_TRUE(candidates.ok()) << candidates.status();
  ASSERT_FALSE(candidates->empty());
  const SupportPlane* table = nullptr;
  for (const SupportPlane& p : candidates->front().support_planes) {
    if (!p.vertical && AngleDeg(p.normal, up_camera) < 2.0) table = &p;
  }
  ASSERT_NE(table, nullptr);
  EXPECT_NEAR(table->d, 1.45 - kTableHeight, 0.005);
  const std::set<uint16_t> found = ObjectsOfPureCandidates(*candidates, scene.truth);
  EXPECT_TRUE(found.contains(kRedBox));
  EXPECT_TRUE(found.contains(kBlueBox));
  EXPECT_TRUE(found.contains(kBall));
}

// A keyboard's top (0.12 m²) and a monitor's screen (0.14 m², raised on a neck) are larger
// than min_plane_area, so the plane search finds them; they are faces of objects standing on
// the table, not supports, and come out as candidates.
TEST(PlaneCandidateGenerator, AKeyboardAndAMonitorOnTheTableAreObjectsNotSupports) {
  const double z = kTableHeight;
  const std::vector<Box> desk_things = {
      {{-0.23, 0.0, z}, {0.23, 0.26, z + 0.025}, kKeyboard, {230, 230, 225}},
      {{-0.28, 0.45, z + 0.08}, {0.28, 0.48, z + 0.33}, kMonitor, {40, 40, 50}},
      {{-0.03, 0.48, z}, {0.03, 0.51, z + 0.08}, kMonitor, {40, 40, 50}}};
  const RenderedScene scene = RenderTabletop(false, {0.0, -0.5, 1.45}, {0.0, 0.35, z}, 0.0, desk_things);
  const Eigen::Vector3f up_camera = (scene.pose.linear().transpose() * Eigen::Vector3d::UnitZ()).cast<float>();
  // The largest share of an object's pixels that one candidate holds.
  auto best_cover = [&](const std::vector<Candidate>& candidates, uint16_t id) {
    double best = 0.0;
    for (const Candidate& c : candidates) {
      int on = 0;
      for (uint32_t px : c.pixels) on += scene.truth[px] == id;
      best = std::max(best, static_cast<double>(on) / PixelsOf(scene.truth, id));
    }
    return best;
  };
  nlohmann::json every_plane;
  every_plane["planes"]["min_support_spacing"] = 0.0;
  auto keeps_all = MakeGenerator("planes", every_plane);
  auto generator = MakeGenerator("planes");
  ASSERT_NE(keeps_all, nullptr);
  ASSERT_NE(generator, nullptr);

  auto before = keeps_all->Generate(scene.frame, scene.intrinsics, {5, 2, true});
  ASSERT_TRUE(before.ok()) << before.status();
  EXPECT_LT(best_cover(*before, kKeyboard), 0.5);
  EXPECT_LT(best_cover(*before, kMonitor), 0.5);

  auto after = generator->Generate(scene.frame, scene.intrinsics, {5, 2, true});
  ASSERT_TRUE(after.ok()) << after.status();
  ASSERT_FALSE(after->empty());
  std::vector<const SupportPlane*> tables;
  for (const SupportPlane& p : after->front().support_planes) {
    if (!p.vertical && AngleDeg(p.normal, up_camera) < 2.0) tables.push_back(&p);
  }
  ASSERT_EQ(tables.size(), 1u);
  EXPECT_NEAR(tables[0]->d, 1.45 - kTableHeight, 0.005);
  const std::set<uint16_t> found = ObjectsOfPureCandidates(*after, scene.truth);
  EXPECT_TRUE(found.contains(kKeyboard));
  EXPECT_TRUE(found.contains(kMonitor));
  EXPECT_GT(best_cover(*after, kKeyboard), 0.8);
  EXPECT_GT(best_cover(*after, kMonitor), 0.7);
}

// In front of a wall only what lies close to it is foreground (max_height_vertical): a
// picture hanging on it is a candidate, a lamp shade hanging 30 cm out from it is not.
TEST(PlaneCandidateGenerator, OnlyWhatHangsCloseToAWallIsForeground) {
  const std::vector<Box> on_the_wall = {
      {{-0.35, kWallY - 0.02, 1.35}, {-0.05, kWallY, 1.6}, kRedBox, {200, 30, 30}},
      {{0.1, kWallY - 0.4, 1.4}, {0.3, kWallY - 0.25, 1.55}, kBlueBox, {30, 60, 200}}};
  const RenderedScene scene =
      RenderTabletop(false, {0.0, -0.5, 1.45}, {0.0, 0.8, 1.1}, 0.0, on_the_wall);
  ASSERT_GT(PixelsOf(scene.truth, kRedBox), 2000);
  ASSERT_GT(PixelsOf(scene.truth, kBlueBox), 2000);
  auto objects_found = [&](const nlohmann::json& options) {
    auto generator = MakeGenerator("planes", options);
    EXPECT_NE(generator, nullptr);
    if (generator == nullptr) return std::set<uint16_t>{};
    auto candidates = generator->Generate(scene.frame, scene.intrinsics, {5, 2, true});
    EXPECT_TRUE(candidates.ok()) << candidates.status();
    if (!candidates.ok()) return std::set<uint16_t>{};
    bool wall = false;
    for (const Candidate& c : *candidates) {
      for (const SupportPlane& p : c.support_planes) wall |= p.vertical;
    }
    EXPECT_TRUE(wall) << "the wall is no support";
    return ObjectsOfPureCandidates(*candidates, scene.truth);
  };
  const std::set<uint16_t> found = objects_found(nullptr);
  EXPECT_TRUE(found.contains(kRedBox));
  EXPECT_FALSE(found.contains(kBlueBox));
  nlohmann::json far;
  far["max_height_vertical"] = 0.5;
  EXPECT_TRUE(objects_found(far).contains(kBlueBox));
}

// A bookcase's shelf board runs into its side panel: the board's top lies within
// max_height_vertical in front of the panel, but it leaves the wall sideways and is furniture,
// not something hanging there. A plaque on the same wall faces the room and stays an object.
// The board (7 cm deep, 1 cm thick) is 0.55 m above the table: out of the table's reach.
TEST(PlaneCandidateGenerator, WhatLeavesAWallSidewaysIsNoObjectOnIt) {
  const std::vector<Box> on_the_wall = {
      {{-0.35, kWallY - 0.02, 1.35}, {-0.05, kWallY, 1.6}, kRedBox, {200, 30, 30}},
      {{0.05, kWallY - 0.07, 1.3}, {0.5, kWallY, 1.31}, kBlueBox, {30, 60, 200}}};
  const RenderedScene scene =
      RenderTabletop(false, {0.0, 0.3, 1.85}, {0.05, kWallY, 1.3}, 0.0, on_the_wall);
  ASSERT_GT(PixelsOf(scene.truth, kRedBox), 2000);
  ASSERT_GT(PixelsOf(scene.truth, kBlueBox), 3000);
  auto generator = MakeGenerator("planes", nullptr);
  ASSERT_NE(generator, nullptr);
  auto candidates = generator->Generate(scene.frame, scene.intrinsics, {5, 2, true});
  ASSERT_TRUE(candidates.ok()) << candidates.status();
  const std::set<uint16_t> found = ObjectsOfPureCandidates(*candidates, scene.truth);
  EXPECT_TRUE(found.contains(kRedBox));
  for (const Candidate& c : *candidates) {
    EXPECT_NE(Majority(c, scene.truth).first, kBlueBox)
        << "the board's top is a candidate of " << c.pixels.size() << " pixels";
  }
}

// The candidates of `scene` with the given generator options, and the objects they are on.
std::vector<Candidate> CandidatesOf(const RenderedScene& scene, const nlohmann::json& options) {
  auto generator = MakeGenerator("planes", options);
  if (generator == nullptr) return {};
  auto candidates = generator->Generate(scene.frame, scene.intrinsics, {5, 2, true});
  EXPECT_TRUE(candidates.ok()) << candidates.status();
  return candidates.ok() ? std::move(*candidates) : std::vector<Candidate>{};
}

bool HasCandidateOn(const std::vector<Candidate>& candidates, const RenderedScene& scene,
                    uint16_t id) {
  return std::any_of(candidates.begin(), candidates.end(),
                     [&](const Candidate& c) { return Majority(c, scene.truth).first == id; });
}

// The tabletop with its boxes and ball and `extra` boxes, seen from higher and further back
// than Tabletop(), so that something tall on the table stays in view.
RenderedScene TabletopFromHigher(const std::vector<Box>& extra) {
  return RenderTabletop(true, {0.0, -0.6, 1.55}, {0.0, 0.35, kTableHeight + 0.1}, 0.0, extra);
}

// Generator options that keep every segment, whatever runs on into structure.
const nlohmann::json kKeepEverySegment = {{"min_cut_edges", 0}};

// A post 0.8 m tall stands on the table beside the boxes: the height limit cuts it at 0.5 m,
// and what is left below is the foot of something taller than any object, not an object.
TEST(PlaneCandidateGenerator, WhatRunsOnAboveTheHeightLimitIsNoCandidate) {
  const std::vector<Box> post = {
      {{-0.45, 0.3, kTableHeight}, {-0.33, 0.36, kTableHeight + 0.8}, kKeyboard, {90, 90, 90}}};
  const RenderedScene scene = TabletopFromHigher(post);
  ASSERT_GT(PixelsOf(scene.truth, kKeyboard), 3000);
  const std::vector<Candidate> kept = CandidatesOf(scene, nullptr);
  EXPECT_FALSE(HasCandidateOn(kept, scene, kKeyboard));
  const std::set<uint16_t> found = ObjectsOfPureCandidates(kept, scene.truth);
  EXPECT_EQ(found, (std::set<uint16_t>{kRedBox, kBlueBox, kBall}));
  EXPECT_TRUE(HasCandidateOn(CandidatesOf(scene, kKeepEverySegment), scene, kKeyboard));
}

// A box 0.56 m tall on the table reaches 6 cm beyond the height limit: as high as a box on a
// shelf whose board went unseen reaches over the shelf below. Its top is no wall going on, so
// the part below the limit stays a candidate.
TEST(PlaneCandidateGenerator, ABoxReachingJustBeyondTheLimitStays) {
  const std::vector<Box> tall_box = {
      {{-0.45, 0.3, kTableHeight}, {-0.3, 0.4, kTableHeight + 0.56}, kKeyboard, {90, 90, 90}}};
  const RenderedScene scene = TabletopFromHigher(tall_box);
  ASSERT_GT(PixelsOf(scene.truth, kKeyboard), 3000);
  EXPECT_TRUE(HasCandidateOn(CandidatesOf(scene, nullptr), scene, kKeyboard));
  nlohmann::json any_rise;
  any_rise["min_cut_rise"] = 0.0;
  EXPECT_FALSE(HasCandidateOn(CandidatesOf(scene, any_rise), scene, kKeyboard));
}

// A shelf board 0.3 m above the table rests on a panel standing on the table. The panel meets
// the board above it without a gap: furniture, not something standing on the table.
TEST(PlaneCandidateGenerator, APanelUnderTheShelfAboveIsNoCandidate) {
  const std::vector<Box> shelf = {
      {{-0.8, 0.5, kTableHeight + 0.30}, {0.1, 1.0, kTableHeight + 0.32}, kMonitor, {150, 120, 90}},
      {{-0.3, 0.5, kTableHeight}, {-0.28, 1.0, kTableHeight + 0.30}, kKeyboard, {90, 90, 90}}};
  const RenderedScene scene = RenderTabletop(true, {0.35, -0.5, 1.45}, {-0.1, 0.6, kTableHeight},
                                             0.0, shelf);
  ASSERT_GT(PixelsOf(scene.truth, kKeyboard), 2000);
  const std::vector<Candidate> kept = CandidatesOf(scene, nullptr);
  EXPECT_FALSE(HasCandidateOn(kept, scene, kKeyboard));
  const std::set<uint16_t> found = ObjectsOfPureCandidates(kept, scene.truth);
  EXPECT_TRUE(found.contains(kRedBox));
  EXPECT_TRUE(found.contains(kBall));
  EXPECT_TRUE(HasCandidateOn(CandidatesOf(scene, kKeepEverySegment), scene, kKeyboard));
}

// A calendar 1.1 cm thick hangs flat on the wall, seen from 2 m. There the plane tolerance
// (0.006 + 0.004 z² = 2.2 cm) would take it for part of the wall; in front of a vertical plane
// the tighter vertical_front_distance_per_m2 (0.006 + 0.001 z² = 1 cm) keeps it apart.
TEST(PlaneCandidateGenerator, AFlatCalendarOnAFarWallStandsOutOfIt) {
  const std::vector<Box> calendar = {
      {{-0.15, kWallY - 0.011, 1.3}, {0.15, kWallY, 1.6}, kRedBox, {200, 30, 30}}};
  const RenderedScene scene =
      RenderTabletop(false, {0.0, kWallY - 2.0, 1.45}, {0.0, kWallY, 1.45}, 0.0, calendar);
  ASSERT_GT(PixelsOf(scene.truth, kRedBox), 3000);
  const std::vector<Candidate> kept = CandidatesOf(scene, nullptr);
  EXPECT_EQ(ObjectsOfPureCandidates(kept, scene.truth), (std::set<uint16_t>{kRedBox}));
  int calendar_pixels = 0;
  for (const Candidate& c : kept) {
    if (Majority(c, scene.truth).first == kRedBox) calendar_pixels += static_cast<int>(c.pixels.size());
  }
  EXPECT_GT(calendar_pixels, 0.8 * PixelsOf(scene.truth, kRedBox));
  nlohmann::json symmetric;
  symmetric["planes"]["vertical_front_distance_per_m2"] = 0.004;
  EXPECT_FALSE(HasCandidateOn(CandidatesOf(scene, symmetric), scene, kRedBox));
}

// A cork board 1.5 cm thick hangs on the wall with a calendar on it, seen from 1.6 m. The
// board is a support of its own: the wall's plane does not take it (what lies in front of a
// vertical plane is on it only within the front tolerance), so the calendar stands out of the
// board's plane, and the board itself is no candidate.
TEST(PlaneCandidateGenerator, ABoardOnTheWallIsASupportForTheCalendarOnIt) {
  const std::vector<Box> board_and_calendar = {
      {{-0.45, kWallY - 0.015, 1.05}, {0.45, kWallY, 1.75}, kMonitor, {150, 110, 70}},
      {{-0.1, kWallY - 0.026, 1.3}, {0.12, kWallY - 0.015, 1.55}, kRedBox, {200, 30, 30}}};
  const RenderedScene scene =
      RenderTabletop(false, {0.0, kWallY - 1.6, 1.4}, {0.0, kWallY, 1.4}, 0.0, board_and_calendar);
  ASSERT_GT(PixelsOf(scene.truth, kRedBox), 5000);
  ASSERT_GT(PixelsOf(scene.truth, kMonitor), 50000);
  const std::vector<Candidate> kept = CandidatesOf(scene, nullptr);
  EXPECT_EQ(ObjectsOfPureCandidates(kept, scene.truth), (std::set<uint16_t>{kRedBox}));
  ASSERT_FALSE(kept.empty());
  int vertical_supports = 0;
  for (const SupportPlane& plane : kept.front().support_planes) vertical_supports += plane.vertical;
  EXPECT_EQ(vertical_supports, 2) << "the wall and the board";
}

// The same board seen from 2.6 m. There the step from the wall to the board (1.5 cm) lies
// within one smooth region's tolerance (0.006 + 0.004 z² = 3.3 cm), and one fit through both
// would lie between them. The region's two layers are told apart: the wall and the board are
// two vertical supports, and two photo frames on the board stand out of it, each a candidate.
TEST(PlaneCandidateGenerator, ABoardOnAFarWallIsASupportOfItsOwn) {
  const std::vector<Box> board_and_frames = {
      {{-0.6, kWallY - 0.015, 1.05}, {0.6, kWallY, 1.75}, kMonitor, {150, 110, 70}},
      {{-0.4, kWallY - 0.04, 1.3}, {-0.15, kWallY - 0.015, 1.55}, kRedBox, {200, 30, 30}},
      {{0.1, kWallY - 0.04, 1.3}, {0.35, kWallY - 0.015, 1.55}, kBlueBox, {30, 60, 200}}};
  const RenderedScene scene =
      RenderTabletop(false, {0.0, kWallY - 2.6, 1.4}, {0.0, kWallY, 1.4}, 0.0, board_and_frames);
  ASSERT_GT(PixelsOf(scene.truth, kMonitor), 25000);
  const std::vector<Candidate> kept = CandidatesOf(scene, nullptr);
  EXPECT_EQ(ObjectsOfPureCandidates(kept, scene.truth), (std::set<uint16_t>{kRedBox, kBlueBox}));
  EXPECT_FALSE(HasCandidateOn(kept, scene, kMonitor)) << "the board is no candidate";
  ASSERT_FALSE(kept.empty());
  int vertical_supports = 0;
  for (const SupportPlane& plane : kept.front().support_planes) vertical_supports += plane.vertical;
  EXPECT_EQ(vertical_supports, 2) << "the wall and the board";
}

TEST(PlaneCandidateGenerator, ExactlyTheObjectsComeOutWithPureMasks) {
  const RenderedScene& scene = Tabletop();
  auto generator = MakeGenerator("planes");
  ASSERT_NE(generator, nullptr);
  auto candidates = generator->Generate(scene.frame, scene.intrinsics, {5, 2, true});
  ASSERT_TRUE(candidates.ok()) << candidates.status();
  ASSERT_EQ(candidates->size(), 3u);
  std::map<uint16_t, const Candidate*> by_object;
  for (const Candidate& c : *candidates) {
    const auto [object, purity] = Majority(c, scene.truth);
    EXPECT_GT(purity, 0.95) << "candidate " << c.id << " on object " << object;
    by_object[object] = &c;
    // Most of the object, too: only the rim by the table and the cells on creases are lost.
    EXPECT_GT(purity * c.pixels.size(), 0.8 * PixelsOf(scene.truth, object)) << object;
  }
  EXPECT_EQ(by_object.size(), 3u);
  EXPECT_EQ(by_object.count(kRedBox), 1u);
  EXPECT_EQ(by_object.count(kBlueBox), 1u);
  EXPECT_EQ(by_object.count(kBall), 1u);
  // Colours are RGB: the red box is red, the blue one blue.
  auto mean_rgb = [](const Candidate& c) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& rgb : c.colors) sum += Eigen::Vector3d(rgb[0], rgb[1], rgb[2]);
    return Eigen::Vector3d(sum / c.colors.size());
  };
  if (by_object.count(kRedBox) && by_object.count(kBlueBox)) {
    const Eigen::Vector3d red = mean_rgb(*by_object[kRedBox]);
    const Eigen::Vector3d blue = mean_rgb(*by_object[kBlueBox]);
    EXPECT_GT(red.x(), 3 * red.z());
    EXPECT_GT(blue.z(), 3 * blue.x());
  }
}

TEST(PlaneCandidateGenerator, CandidatesCarryTheirFrameAndConsistentGeometry) {
  const RenderedScene& scene = Tabletop();
  auto generator = MakeGenerator("planes");
  ASSERT_NE(generator, nullptr);
  auto candidates = generator->Generate(scene.frame, scene.intrinsics, {5, 2, false});
  ASSERT_TRUE(candidates.ok()) << candidates.status();
  ASSERT_FALSE(candidates->empty());
  const Eigen::Isometry3f pose = scene.pose.cast<float>();
  for (size_t k = 0; k < candidates->size(); ++k) {
    const Candidate& c = (*candidates)[k];
    EXPECT_EQ(c.id, (uint64_t{5} << 12) | k);
    EXPECT_EQ(c.frame_id, 5u);
    EXPECT_EQ(c.sequence_id, 2u);
    EXPECT_FALSE(c.frame_kept);
    EXPECT_DOUBLE_EQ(c.timestamp, 12.5);
    EXPECT_EQ(c.image_width, 640);
    EXPECT_EQ(c.image_height, 480);
    EXPECT_TRUE(c.pose.isApprox(scene.pose));
    EXPECT_TRUE(c.features.fpfh_1cm.empty());  // descriptors are ComputeFeatures' job
    ASSERT_EQ(c.points_camera.size(), c.pixels.size());
    ASSERT_EQ(c.points_world.size(), c.pixels.size());
    ASSERT_EQ(c.colors.size(), c.pixels.size());
    EXPECT_TRUE(std::is_sorted(c.pixels.begin(), c.pixels.end()));
    EXPECT_EQ(std::adjacent_find(c.pixels.begin(), c.pixels.end()), c.pixels.end());
    if (k > 0) {
      EXPECT_LT((*candidates)[k - 1].pixels.front(), c.pixels.front());
    }
    // WorldPoints recomputes exactly these floats from the camera points and the pose (the
    // pipeline drops points_world once the features are computed).
    Candidate camera_only = c;
    camera_only.points_world.clear();
    std::vector<Eigen::Vector3f> scratch;
    EXPECT_EQ(WorldPoints(camera_only, scratch), c.points_world);
    EXPECT_GT(c.objectness, 0.5f);  // free-standing objects of plausible size
    EXPECT_LE(c.objectness, 1.0f);
    for (size_t i = 0; i < c.pixels.size(); ++i) {
      // The point is the back-projection of its pixel's depth ...
      const int u = static_cast<int>(c.pixels[i] % 640);
      const int v = static_cast<int>(c.pixels[i] / 640);
      const float z = scene.frame.depth.at<float>(v, u);
      ASSERT_FLOAT_EQ(c.points_camera[i].z(), z);
      ASSERT_NEAR(c.points_camera[i].x(), (u - 319.5) * z / 525.0, 1e-5);
      ASSERT_NEAR(c.points_camera[i].y(), (v - 239.5) * z / 525.0, 1e-5);
      // ... its world point is pose * camera point ...
      ASSERT_LT((c.points_world[i] - pose * c.points_camera[i]).norm(), 1e-5f);
      // ... and its colour the pixel's, as RGB.
      const cv::Vec3b bgr = scene.frame.color.at<cv::Vec3b>(v, u);
      ASSERT_EQ(c.colors[i][0], bgr[2]);
      ASSERT_EQ(c.colors[i][2], bgr[0]);
    }
  }
}

TEST(PlaneCandidateGenerator, WorldPointsEqualCameraPointsWithoutAPose) {
  RenderedScene scene = RenderTabletop();
  scene.frame.pose.reset();
  auto generator = MakeGenerator("planes");
  ASSERT_NE(generator, nullptr);
  auto candidates = generator->Generate(scene.frame, scene.intrinsics, {0, 0, true});
  ASSERT_TRUE(candidates.ok()) << candidates.status();
  // Up comes from the largest plane near the image's up direction: the same table.
  ASSERT_EQ(candidates->size(), 3u);
  for (const Candidate& c : *candidates) {
    EXPECT_TRUE(c.pose.isApprox(Eigen::Isometry3d::Identity()));
    EXPECT_EQ(c.points_world, c.points_camera);
  }
}

TEST(PlaneCandidateGenerator, WorldUpFromThePoseFindsTheSamePlanes) {
  const RenderedScene& scene = Tabletop();
  auto with_up = MakeGenerator("planes", {{"planes", {{"world_up", {0.0, 0.0, 1.0}}}}});
  auto guessed = MakeGenerator("planes");
  ASSERT_NE(with_up, nullptr);
  ASSERT_NE(guessed, nullptr);
  auto a = with_up->Generate(scene.frame, scene.intrinsics, {1, 0, true});
  auto b = guessed->Generate(scene.frame, scene.intrinsics, {1, 0, true});
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), b->size());
  ASSERT_FALSE(a->empty());
  ASSERT_EQ(a->front().support_planes.size(), b->front().support_planes.size());
  for (size_t k = 0; k < a->size(); ++k) EXPECT_EQ((*a)[k].pixels, (*b)[k].pixels);

  // With up along world x, the table and the wall are both perpendicular to up: both count
  // as vertical supports, none as horizontal.
  auto sideways = MakeGenerator("planes", {{"planes", {{"world_up", {1.0, 0.0, 0.0}}}}});
  ASSERT_NE(sideways, nullptr);
  auto c = sideways->Generate(scene.frame, scene.intrinsics, {1, 0, true});
  ASSERT_TRUE(c.ok());
  for (const Candidate& cand : *c) {
    for (const SupportPlane& p : cand.support_planes) EXPECT_TRUE(p.vertical);
  }
}

TEST(PlaneCandidateGenerator, ColourSplitsTheTouchingBoxes) {
  // The boxes touch with coplanar front faces: without the colour step they are one segment.
  const RenderedScene& scene = Tabletop();
  auto geometry_only = MakeGenerator("planes", {{"segmentation", {{"color_scale", 0.0}}}});
  ASSERT_NE(geometry_only, nullptr);
  auto candidates = geometry_only->Generate(scene.frame, scene.intrinsics, {0, 0, true});
  ASSERT_TRUE(candidates.ok()) << candidates.status();
  ASSERT_EQ(candidates->size(), 2u);
  int with_both_boxes = 0;
  for (const Candidate& c : *candidates) {
    std::map<uint16_t, int> hits;
    for (uint32_t px : c.pixels) ++hits[scene.truth[px]];
    with_both_boxes += hits[kRedBox] > 1000 && hits[kBlueBox] > 1000;
  }
  EXPECT_EQ(with_both_boxes, 1);
}

TEST(PlaneCandidateGenerator, FinerStepFindsTheSameObjects) {
  const RenderedScene& scene = Tabletop();
  auto fine = MakeGenerator("planes", {{"segmentation", {{"step", 2}}}});
  ASSERT_NE(fine, nullptr);
  auto candidates = fine->Generate(scene.frame, scene.intrinsics, {0, 0, true});
  ASSERT_TRUE(candidates.ok()) << candidates.status();
  ASSERT_EQ(candidates->size(), 3u);
  std::map<uint16_t, int> objects;
  for (const Candidate& c : *candidates) {
    const auto [object, purity] = Majority(c, scene.truth);
    EXPECT_GT(purity, 0.95);
    ++objects[object];
  }
  EXPECT_EQ(objects.size(), 3u);
}

TEST(PlaneCandidateGenerator, SizeFiltersDropSmallAndLargeSegments) {
  const RenderedScene& scene = Tabletop();
  // The ball covers fewer pixels than either box: a minimum between them drops only it.
  const int ball = PixelsOf(scene.truth, kBall);
  const int smallest_box = std::min(PixelsOf(scene.truth, kRedBox), PixelsOf(scene.truth, kBlueBox));
  ASSERT_LT(ball, smallest_box);
  auto no_small = MakeGenerator("planes", {{"segmentation", {{"min_pixels", ball + 1}}}});
  ASSERT_NE(no_small, nullptr);
  auto candidates = no_small->Generate(scene.frame, scene.intrinsics, {0, 0, true});
  ASSERT_TRUE(candidates.ok());
  ASSERT_EQ(candidates->size(), 2u);
  for (const Candidate& c : *candidates) EXPECT_NE(Majority(c, scene.truth).first, kBall);

  // The red box stands 0.20 m tall; the blue box (0.10 m cube) and the ball (0.12 m) are
  // smaller in every direction: max_extent 0.165 drops only the red box.
  auto no_large = MakeGenerator("planes", {{"segmentation", {{"max_extent", 0.165}}}});
  ASSERT_NE(no_large, nullptr);
  candidates = no_large->Generate(scene.frame, scene.intrinsics, {0, 0, true});
  ASSERT_TRUE(candidates.ok());
  ASSERT_EQ(candidates->size(), 2u);
  for (const Candidate& c : *candidates) EXPECT_NE(Majority(c, scene.truth).first, kRedBox);

  // More than max_pixels_fraction of the image is huge.
  const int largest = std::max({ball, PixelsOf(scene.truth, kRedBox), PixelsOf(scene.truth, kBlueBox)});
  auto no_huge = MakeGenerator(
      "planes", {{"segmentation", {{"max_pixels_fraction", 0.9 * largest / (640.0 * 480.0)}}}});
  ASSERT_NE(no_huge, nullptr);
  candidates = no_huge->Generate(scene.frame, scene.intrinsics, {0, 0, true});
  ASSERT_TRUE(candidates.ok());
  EXPECT_EQ(candidates->size(), 2u);
}

TEST(PlaneCandidateGenerator, AnEmptyTableGivesNoCandidates) {
  const RenderedScene empty = RenderTabletop(/*with_objects=*/false);
  auto generator = MakeGenerator("planes");
  ASSERT_NE(generator, nullptr);
  auto candidates = generator->Generate(empty.frame, empty.intrinsics, {0, 0, true});
  ASSERT_TRUE(candidates.ok()) << candidates.status();
  EXPECT_TRUE(candidates->empty());
}

TEST(PlaneCandidateGenerator, SameInputSameOutput) {
  const RenderedScene& scene = Tabletop();
  auto generator = MakeGenerator("planes");
  ASSERT_NE(generator, nullptr);
  auto a = generator->Generate(scene.frame, scene.intrinsics, {9, 1, true});
  auto b = generator->Generate(scene.frame, scene.intrinsics, {9, 1, true});
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), b->size());
  for (size_t k = 0; k < a->size(); ++k) {
    EXPECT_EQ((*a)[k].id, (*b)[k].id);
    EXPECT_EQ((*a)[k].pixels, (*b)[k].pixels);
    EXPECT_EQ((*a)[k].points_camera, (*b)[k].points_camera);
    EXPECT_EQ((*a)[k].objectness, (*b)[k].objectness);
  }
}

TEST(DepthSegmentGenerator, FindsTheObjectsWithoutPlanes) {
  const RenderedScene& scene = Tabletop();
  auto generator = MakeGenerator("depth_segments");
  ASSERT_NE(generator, nullptr);
  auto candidates = generator->Generate(scene.frame, scene.intrinsics, {4, 0, true});
  ASSERT_TRUE(candidates.ok()) << candidates.status();
  // The table and the wall are larger than max_extent; the objects end at concave creases.
  ASSERT_EQ(candidates->size(), 3u);
  std::map<uint16_t, int> objects;
  for (const Candidate& c : *candidates) {
    EXPECT_TRUE(c.support_planes.empty());
    const auto [object, purity] = Majority(c, scene.truth);
    EXPECT_GT(purity, 0.95) << object;
    EXPECT_GT(purity * c.pixels.size(), 0.8 * PixelsOf(scene.truth, object)) << object;
    ++objects[object];
  }
  EXPECT_EQ(objects.size(), 3u);
  EXPECT_EQ(objects.count(kTable), 0u);
}

// ---- Input errors ----------------------------------------------------------------------------

TEST(CandidateGenerator, RejectsFramesItCannotRead) {
  auto generator = MakeGenerator("planes");
  ASSERT_NE(generator, nullptr);
  const CameraIntrinsics intrinsics = CameraIntrinsics::KinectAt(640, 480);
  Frame frame;
  frame.source = "stream x frame 4";
  auto result = generator->Generate(frame, intrinsics, {});
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("stream x frame 4: no depth image"));

  frame.depth = cv::Mat(480, 640, CV_16UC1, cv::Scalar(0));
  frame.color = cv::Mat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  result = generator->Generate(frame, intrinsics, {});
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("depth must be CV_32FC1"));

  frame.depth = cv::Mat(480, 640, CV_32FC1, cv::Scalar(1.0f));
  frame.color = cv::Mat(240, 320, CV_8UC3, cv::Scalar(0, 0, 0));
  result = generator->Generate(frame, intrinsics, {});
  EXPECT_THAT(std::string(result.status().message()),
              HasSubstr("colour is 320x240 but depth is 640x480"));

  frame.color = cv::Mat(480, 640, CV_8UC1, cv::Scalar(0));
  result = generator->Generate(frame, intrinsics, {});
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("colour must be CV_8UC3"));

  frame.color = cv::Mat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  result = generator->Generate(frame, CameraIntrinsics::KinectAt(320, 240), {});
  EXPECT_THAT(std::string(result.status().message()),
              HasSubstr("images are 640x480 but the intrinsics are 320x240"));

  result = generator->Generate(frame, intrinsics, {uint64_t{1} << 52, 0, true});
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("does not fit candidate ids"));

  // A flat wall of depth 1 m and no colour: readable, nothing on it.
  result = generator->Generate(frame, intrinsics, {});
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(result->empty());
}

TEST(CandidateGenerator, NanAndInfiniteDepthCountAsMissing) {
  RenderedScene scene = RenderTabletop();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      if (scene.frame.depth.at<float>(v, u) == 0.0f) {
        scene.frame.depth.at<float>(v, u) = (u % 2) ? nan : std::numeric_limits<float>::infinity();
      }
    }
  }
  auto generator = MakeGenerator("planes");
  ASSERT_NE(generator, nullptr);
  auto with_nan = generator->Generate(scene.frame, scene.intrinsics, {0, 0, true});
  auto clean = generator->Generate(Tabletop().frame, scene.intrinsics, {0, 0, true});
  ASSERT_TRUE(with_nan.ok() && clean.ok());
  ASSERT_EQ(with_nan->size(), clean->size());
  for (size_t k = 0; k < clean->size(); ++k) EXPECT_EQ((*with_nan)[k].pixels, (*clean)[k].pixels);
}

// ---- Registry and options --------------------------------------------------------------------

TEST(CandidateGeneratorRegistry, ListsTheBuiltinGenerators) {
  const CandidateGeneratorRegistry& registry = CandidateGeneratorRegistry::Builtin();
  EXPECT_EQ(registry.NameList(), "depth_segments, planes");
  ASSERT_NE(registry.Find(CandidateGeneratorRegistry::kDefaultGenerator), nullptr);
  const CandidateGeneratorInfo* planes = registry.Find("planes");
  ASSERT_NE(planes, nullptr);
  EXPECT_FALSE(planes->description.empty());
  EXPECT_EQ(planes->default_options["max_height"], 0.5);
  EXPECT_EQ(planes->default_options["segmentation"]["step"], 4);
  const CandidateGeneratorInfo* depth = registry.Find("depth_segments");
  ASSERT_NE(depth, nullptr);
  EXPECT_EQ(depth->default_options["segmentation"]["max_extent"], 0.6);
  auto generator = registry.Create("depth_segments");
  ASSERT_TRUE(generator.ok());
  EXPECT_EQ((*generator)->name(), "depth_segments");
}

TEST(CandidateGeneratorRegistry, UnknownNamesAndBadOptionsAreErrors) {
  const CandidateGeneratorRegistry& registry = CandidateGeneratorRegistry::Builtin();
  auto unknown = registry.Create("grabcut");
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(unknown.status().message()),
              HasSubstr("unknown candidate generator 'grabcut' (known: depth_segments, planes)"));

  auto bad_step = registry.Create("planes", {{"segmentation", {{"step", 0}}}});
  EXPECT_EQ(bad_step.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad_step.status().message()),
              HasSubstr("options of candidate generator 'planes': segmentation.step must lie in [1, 16], got 0"));

  auto typo = registry.Create("planes", {{"segmentation", {{"stpe", 2}}}});
  EXPECT_EQ(typo.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(typo.status().message()), HasSubstr("segmentation has no option 'stpe'"));

  auto wrong_type = registry.Create("planes", {{"max_height", "high"}});
  EXPECT_EQ(wrong_type.status().code(), absl::StatusCode::kInvalidArgument);

  auto not_object = registry.Create("planes", nlohmann::json::array({1, 2}));
  EXPECT_THAT(std::string(not_object.status().message()), HasSubstr("must be a JSON object"));

  auto bad_height = registry.Create("planes", {{"max_height", -1.0}});
  EXPECT_THAT(std::string(bad_height.status().message()), HasSubstr("max_height must lie in"));

  auto bad_up = registry.Create("planes", {{"planes", {{"world_up", {0.0, 0.0, 0.0}}}}});
  EXPECT_THAT(std::string(bad_up.status().message()),
              HasSubstr("planes.world_up must be a finite non-zero vector"));

  auto bad_extents = registry.Create(
      "depth_segments", {{"segmentation", {{"min_object_extent", 0.6}, {"max_object_extent", 0.5}}}});
  EXPECT_THAT(std::string(bad_extents.status().message()),
              HasSubstr("segmentation.min_object_extent (0.6) must not exceed"));
}

TEST(CandidateGeneratorRegistry, RegisteringANameTwiceFails) {
  CandidateGeneratorRegistry registry;
  registry.Add<PlaneCandidateGenerator>();
  CandidateGeneratorInfo again;
  again.name = "planes";
  again.factory = [](const nlohmann::json&) -> absl::StatusOr<std::unique_ptr<CandidateGenerator>> {
    return absl::UnimplementedError("never called");
  };
  EXPECT_EQ(registry.Register(again).code(), absl::StatusCode::kAlreadyExists);
  again.name = "";
  EXPECT_EQ(registry.Register(again).code(), absl::StatusCode::kInvalidArgument);
  again.name = "other";
  again.factory = nullptr;
  EXPECT_EQ(registry.Register(again).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(registry.NameList(), "planes");
}

TEST(CandidateGeneratorOptions, JsonRoundTripsEveryField) {
  PlaneCandidateGenerator::Options options;
  options.max_height = 0.3;
  options.max_height_vertical = 0.12;
  options.planes.min_support_spacing = 0.07;
  options.segmentation.step = 2;
  options.segmentation.color_split_distance = 11.0;
  options.segmentation.min_core_fraction = 0.2;
  options.planes.world_up = std::array<double, 3>{0.0, 0.0, 1.0};
  options.planes.find_vertical = false;
  options.planes.camera_up_hint = {0.0, -0.8, -0.6};
  options.planes.grazing_angle_deg = 7.5;
  options.planes.vertical_front_distance_per_m2 = 0.002;
  options.join_container_insides = false;
  options.split_stacked_layers = false;
  options.min_cut_edges = 7;
  options.min_cut_rise = 0.25;
  const nlohmann::json j = options;
  const PlaneCandidateGenerator::Options back = j.get<PlaneCandidateGenerator::Options>();
  EXPECT_EQ(nlohmann::json(back), j);
  EXPECT_EQ(back.segmentation.step, 2);
  ASSERT_TRUE(back.planes.world_up.has_value());
  EXPECT_EQ((*back.planes.world_up)[2], 1.0);
  EXPECT_FALSE(back.planes.find_vertical);
  EXPECT_EQ(back.planes.grazing_angle_deg, 7.5);
  EXPECT_EQ(back.planes.min_support_spacing, 0.07);
  EXPECT_EQ(back.planes.vertical_front_distance_per_m2, 0.002);
  EXPECT_EQ(back.max_height_vertical, 0.12);
  EXPECT_FALSE(back.join_container_insides);
  EXPECT_FALSE(back.split_stacked_layers);
  EXPECT_EQ(back.min_cut_edges, 7);
  EXPECT_EQ(back.min_cut_rise, 0.25);
  EXPECT_TRUE(back.Validate().ok());

  // Defaults: world_up unknown, written as null, read back as unknown.
  const nlohmann::json defaults = PlaneCandidateGenerator::Options{};
  EXPECT_TRUE(defaults["planes"]["world_up"].is_null());
  EXPECT_FALSE(defaults.get<PlaneCandidateGenerator::Options>().planes.world_up.has_value());

  DepthSegmentGenerator::Options depth;
  depth.max_depth = 2.0;
  const nlohmann::json dj = depth;
  EXPECT_EQ(nlohmann::json(dj.get<DepthSegmentGenerator::Options>()), dj);
}

TEST(CandidateGeneratorOptions, ValidateNamesTheField) {
  SegmentationOptions s;
  s.max_pixels_fraction = 0.0;
  EXPECT_THAT(std::string(s.Validate().message()), HasSubstr("segmentation.max_pixels_fraction"));
  s = {};
  s.concave_angle_deg = 0.0;
  EXPECT_THAT(std::string(s.Validate().message()), HasSubstr("segmentation.concave_angle_deg"));
  s = {};
  s.depth_noise = 0.0;
  s.depth_step_ratio = 0.0;
  EXPECT_THAT(std::string(s.Validate().message()), HasSubstr("both 0"));
  PlaneSearchOptions p;
  p.orientation_tolerance_deg = 60.0;
  EXPECT_THAT(std::string(p.Validate().message()), HasSubstr("planes.orientation_tolerance_deg"));
  p = {};
  p.min_plane_area = -1.0;
  EXPECT_THAT(std::string(p.Validate().message()), HasSubstr("planes.min_plane_area must be > 0"));
  p = {};
  p.grazing_angle_deg = 50.0;
  EXPECT_THAT(std::string(p.Validate().message()), HasSubstr("planes.grazing_angle_deg"));
  p = {};
  p.vertical_front_distance_per_m2 = -0.001;
  EXPECT_THAT(std::string(p.Validate().message()), HasSubstr("planes.vertical_front_distance_per_m2"));
  p = {};
  p.min_support_spacing = -0.1;
  EXPECT_THAT(std::string(p.Validate().message()), HasSubstr("planes.min_support_spacing"));
  PlaneCandidateGenerator::Options g;
  g.max_height_vertical = 0.0;
  EXPECT_THAT(std::string(g.Validate().message()), HasSubstr("max_height_vertical"));
  g = {};
  g.min_cut_edges = -1;
  EXPECT_THAT(std::string(g.Validate().message()), HasSubstr("min_cut_edges"));
  g = {};
  g.min_cut_rise = -0.1;
  EXPECT_THAT(std::string(g.Validate().message()), HasSubstr("min_cut_rise"));
  EXPECT_TRUE(PlaneCandidateGenerator::Options{}.Validate().ok());
  EXPECT_TRUE(SegmentationOptions{}.Validate().ok());
  EXPECT_TRUE(PlaneSearchOptions{}.Validate().ok());
  EXPECT_TRUE(DepthSegmentGenerator::Options{}.Validate().ok());
}

}  // namespace
}  // namespace lrod::discovery
