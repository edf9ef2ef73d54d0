#include "discovery/rgbd_cells.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "discovery/candidate_generator.h"

namespace lrod::discovery::internal {
namespace {

// A 10 x 6 cell grid seen by a camera with up = -y: the outer wall of an open pot (rows 3-5,
// 1 m away, from the table 30 cm below the camera up to its rim 10 cm higher) and, above it in
// the image, a segment 15 cm further away (rows 0-2) whose lowest cell lies `far_low` below
// the camera and whose highest `far_high`.
struct PotScene {
  CellGrid grid;
  std::vector<int32_t> labels;
};

// A grid of cols x rows cells of 4 x 4 pixels, without depth, normals or colour.
CellGrid EmptyGrid(int cols, int rows) {
  CellGrid g;
  g.step = 4;
  g.cols = cols;
  g.rows = rows;
  g.width = 4 * cols;
  g.height = 4 * rows;
  g.fx = g.fy = 525.0f;
  g.depth_noise = 0.005f;
  g.depth_step_ratio = 0.005f;
  const int n = g.size();
  g.points.assign(n, Eigen::Vector3f::Zero());
  g.normals.assign(n, Eigen::Vector3f::Zero());
  g.lab.assign(n, Eigen::Vector3f::Zero());
  g.pixel_count.assign(n, 16);
  return g;
}

PotScene Scene(float far_low, float far_high) {
  PotScene s;
  s.grid = EmptyGrid(10, 6);
  CellGrid& g = s.grid;
  const int n = g.size();
  s.labels.assign(n, kNoLabel);
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 2; c <= 7; ++c) {
      const int i = r * g.cols + c;
      const float x = 0.04f * static_cast<float>(c - 5);
      if (r >= 3) {  // the wall: height -0.30 at row 5 up to -0.20 at row 3
        g.points[i] = {x, 0.30f - 0.05f * static_cast<float>(5 - r), 1.0f};
        s.labels[i] = 1;
      } else {  // beyond: height far_high at row 0 down to far_low at row 2
        const float h = far_high + (far_low - far_high) * static_cast<float>(r) / 2.0f;
        g.points[i] = {x, -h, 1.15f};
        s.labels[i] = 0;
      }
    }
  }
  return s;
}

const Eigen::Vector3f kUp(0.0f, -1.0f, 0.0f);

TEST(JoinContainerInsides, JoinsTheInsideBeyondTheRimToTheWall) {
  PotScene s = Scene(/*far_low=*/-0.28f, /*far_high=*/-0.20f);
  EXPECT_EQ(JoinContainerInsides(s.grid, kUp, s.labels, 2), 1);
  for (int i = 0; i < s.grid.size(); ++i) {
    if (s.grid.Valid(i)) {
      EXPECT_EQ(s.labels[i], 0) << i;
    }
  }
}

TEST(JoinContainerInsides, LeavesAnObjectStandingBehindApart) {
  // Reaching down to the table: something standing behind the pot.
  PotScene s = Scene(/*far_low=*/-0.30f, /*far_high=*/-0.20f);
  const std::vector<int32_t> before = s.labels;
  EXPECT_EQ(JoinContainerInsides(s.grid, kUp, s.labels, 2), 2);
  EXPECT_EQ(s.labels, before);
}

TEST(JoinContainerInsides, LeavesATallerSegmentApart) {
  // Its top 8 cm above the rim: not the inside of this pot.
  PotScene s = Scene(/*far_low=*/-0.28f, /*far_high=*/-0.12f);
  EXPECT_EQ(JoinContainerInsides(s.grid, kUp, s.labels, 2), 2);
}

TEST(JoinContainerInsides, NeedsTheDepthJumpAndAnUp) {
  PotScene s = Scene(-0.28f, -0.20f);
  for (int i = 0; i < s.grid.size(); ++i) {
    if (s.labels[i] == 0) s.grid.points[i].z() = 1.0f;  // the same depth: no rim between them
  }
  EXPECT_EQ(JoinContainerInsides(s.grid, kUp, s.labels, 2), 2);
  PotScene t = Scene(-0.28f, -0.20f);
  EXPECT_EQ(JoinContainerInsides(t.grid, Eigen::Vector3f::Zero(), t.labels, 2), 2);
}

// Gives segment `label`'s cells normals that face the camera and turn toward a point 10 cm in
// front of the segment's centroid: a concave surface, like the inside of a bowl.
void MakeConcave(PotScene& s, int32_t label) {
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  int cells = 0;
  for (int i = 0; i < s.grid.size(); ++i) {
    if (s.labels[i] != label) continue;
    centroid += s.grid.points[i];
    ++cells;
  }
  const Eigen::Vector3f focus = centroid / static_cast<float>(cells) - Eigen::Vector3f(0, 0, 0.1f);
  for (int i = 0; i < s.grid.size(); ++i) {
    if (s.labels[i] == label) s.grid.normals[i] = (focus - s.grid.points[i]).normalized();
  }
}

TEST(JoinContainerInsides, JoinsABowlsInsideThatReachesAsLowAsItsWall) {
  // As low as the table, like something standing behind; but concave, so the inside.
  PotScene s = Scene(/*far_low=*/-0.30f, /*far_high=*/-0.20f);
  MakeConcave(s, 0);
  EXPECT_EQ(JoinContainerInsides(s.grid, kUp, s.labels, 2), 1);
  // Flat, facing the camera: an object behind stays apart.
  PotScene flat = Scene(-0.30f, -0.20f);
  for (int i = 0; i < flat.grid.size(); ++i) {
    if (flat.labels[i] == 0) flat.grid.normals[i] = {0.0f, 0.0f, -1.0f};
  }
  EXPECT_EQ(JoinContainerInsides(flat.grid, kUp, flat.labels, 2), 2);
}

TEST(JoinContainerInsides, JoinsConcavePiecesOfOneInsideOnly) {
  // The inside of a sphere of radius 12 cm, 1 m away, cut into two segments (rows 0-2, 3-5).
  auto inside = [](bool concave_bottom) {
    PotScene s;
    s.grid = EmptyGrid(8, 6);
    s.labels.assign(s.grid.size(), kNoLabel);
    const Eigen::Vector3f centre(0.0f, 0.0f, 1.0f);
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 8; ++c) {
        const int i = r * 8 + c;
        const float u = 0.11f * (static_cast<float>(c) - 3.5f), v = 0.11f * (static_cast<float>(r) - 2.5f);
        const Eigen::Vector3f p = centre + 0.12f * Eigen::Vector3f(u, v, std::sqrt(1.0f - u * u - v * v));
        s.grid.points[i] = p;
        s.grid.normals[i] = (centre - p).normalized();
        s.labels[i] = r < 3 ? 0 : 1;
        if (!concave_bottom && r >= 3) s.grid.normals[i] = {0.0f, 0.0f, -1.0f};
      }
    }
    return s;
  };
  PotScene bowl = inside(true);
  EXPECT_EQ(JoinContainerInsides(bowl.grid, kUp, bowl.labels, 2), 1);
  PotScene half = inside(false);
  EXPECT_EQ(JoinContainerInsides(half.grid, kUp, half.labels, 2), 2);
}

// An 8 x 4 cell grid: a wall 2 m away (label 0, rows 0-2) above a support plane (row 3), and
// a box 1 m away in front of the wall (label 1, rows 1-2, columns 3-4) standing on the plane.
struct BoxBeforeWall {
  CellGrid grid;
  std::vector<int32_t> labels;
  std::vector<CellKind> kind;
};

BoxBeforeWall BoxScene() {
  BoxBeforeWall s;
  s.grid = EmptyGrid(8, 4);
  CellGrid& g = s.grid;
  const int n = g.size();
  s.labels.assign(n, kNoLabel);
  s.kind.assign(n, CellKind::kFree);
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      const int i = r * g.cols + c;
      const bool box = r >= 1 && r <= 2 && c >= 3 && c <= 4;
      const float z = box ? 1.0f : 2.0f;
      g.points[i] = {0.01f * static_cast<float>(c) * z, 0.01f * static_cast<float>(r) * z, z};
      if (r == 3) {
        s.kind[i] = CellKind::kPlane;
      } else {
        s.labels[i] = box ? 1 : 0;
      }
    }
  }
  return s;
}

TEST(OutlineSeparation, AnOccludingEdgeSeparatesTheNearSideOnly) {
  const BoxBeforeWall s = BoxScene();
  const std::vector<float> separation = OutlineSeparation(s.grid, s.labels, 2, s.kind, 0.97f);
  ASSERT_EQ(separation.size(), 2u);
  // The box: 6 edges down to the wall, 2 onto the plane, all physical.
  EXPECT_FLOAT_EQ(separation[1], 1.0f);
  // The wall: 6 edges onto the plane against 14 on the image border; the 6 edges up to the
  // box, which hides the wall behind it, count for neither (they would make it 12 of 26).
  EXPECT_FLOAT_EQ(separation[0], 6.0f / 20.0f);
}

TEST(OutlineSeparation, MissingDepthIsPhysicalAndNoOutlineScoresZero) {
  BoxBeforeWall s = BoxScene();
  // The box's cells lose their depth: the wall's 6 edges to them are missing depth, physical,
  // as are its 6 onto the plane, against 14 on the border.
  for (int i = 0; i < s.grid.size(); ++i) {
    if (s.labels[i] == 1) {
      s.grid.points[i] = Eigen::Vector3f::Zero();
      s.kind[i] = CellKind::kInvalid;
      s.labels[i] = kNoLabel;
    }
  }
  std::vector<float> separation = OutlineSeparation(s.grid, s.labels, 3, s.kind, 0.97f);
  EXPECT_FLOAT_EQ(separation[0], 12.0f / 26.0f);
  EXPECT_FLOAT_EQ(separation[1], 0.0f);  // no cells left
  EXPECT_FLOAT_EQ(separation[2], 0.0f);
}

// A 12 x 4 cell grid of one surface 1 m away, seen from the front, its columns bending about
// a vertical axis: column c has the facing normal (-sin φ, 0, -cos φ) at φ = angle_of(c), and
// its points lie on `point_of(φ)`.
template <typename AngleOf, typename PointOf>
CellGrid BentSurface(AngleOf angle_of, PointOf point_of) {
  CellGrid g = EmptyGrid(12, 4);
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      const int i = r * g.cols + c;
      const float phi = angle_of(c);
      g.points[i] = point_of(phi, c);
      g.points[i].y() = 0.012f * static_cast<float>(r);
      g.normals[i] = Eigen::Vector3f(-std::sin(phi), 0.0f, -std::cos(phi));
    }
  }
  return g;
}

// Labels of SegmentCells on every cell of `grid`, geometry only (depth jumps and concave
// creases); returns the segment count.
int GeometricSegments(const CellGrid& grid, std::vector<int32_t>* labels) {
  SegmentationOptions options;
  options.color_scale = 0.0;
  const std::vector<uint8_t> mask(grid.size(), 1);
  const std::vector<CellKind> kind(grid.size(), CellKind::kFree);
  return SegmentCells(grid, mask, kind, options, *labels);
}

// The label of every cell of column c, or kNoLabel when its cells disagree.
int32_t ColumnLabel(const CellGrid& grid, const std::vector<int32_t>& labels, int c) {
  for (int r = 1; r < grid.rows; ++r) {
    if (labels[r * grid.cols + c] != labels[c]) return kNoLabel;
  }
  return labels[c];
}

// The inside of a vertical cylinder of `radius` whose far wall is 1 m away, turning by
// `column_angle` radians from one column to the next.
CellGrid CylinderInside(float radius, float column_angle) {
  return BentSurface([&](int c) { return column_angle * static_cast<float>(c - 6); },
                     [&](float phi, int) {
                       return Eigen::Vector3f(radius * std::sin(phi), 0.0f,
                                              1.0f - radius + radius * std::cos(phi));
                     });
}

// The inside corner of a shelf seen from the front, with no board in view: its back (1 m
// away, 60 columns) bends round a 9.7 cm radius (20 columns of 4.5°) into a side panel coming
// towards the camera (20 columns). Cells lie 7.6 mm apart, as 4-pixel cells at 1 m do.
CellGrid ShelfCorner() {
  constexpr float kSpacing = 0.0076f;
  constexpr float kRadius = 0.097f;
  constexpr float kTurn = 0.0785f;  // radians per bend column
  CellGrid g = EmptyGrid(100, 80);
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      const int i = r * g.cols + c;
      Eigen::Vector3f p;
      float phi = 0.0f;
      if (c < 60) {  // the back, up to x = 0
        p = {kSpacing * static_cast<float>(c - 60), 0.0f, 1.0f};
      } else if (c < 80) {  // the bend about the axis at (0, z = 1 - r)
        phi = kTurn * static_cast<float>(c - 59);
        p = {kRadius * std::sin(phi), 0.0f, 1.0f - kRadius + kRadius * std::cos(phi)};
      } else {  // the side panel at x = r
        phi = 0.5f * static_cast<float>(M_PI);
        p = {kRadius, 0.0f, 1.0f - kRadius - kSpacing * static_cast<float>(c - 79)};
      }
      p.y() = kSpacing * static_cast<float>(r - 40);
      g.points[i] = p;
      g.normals[i] = Eigen::Vector3f(-std::sin(phi), 0.0f, -std::cos(phi));
    }
  }
  return g;
}

// The normals blend round the corner, so the back and the side grow one smooth region that
// no plane fits, and it has no up-facing cells to start from (no floor, no board). The back
// is still a vertical support, found from the region's most common normal.
TEST(DetectSupportPlanes, FindsTheBackOfACornerWithNoFloorInView) {
  const std::vector<DetectedPlane> planes =
      DetectSupportPlanes(ShelfCorner(), PlaneSearchOptions{}, Eigen::Vector3f::Zero());
  // Largest first: the back, then (from what is left of the region) the side.
  ASSERT_FALSE(planes.empty());
  const SupportPlane& back = planes[0].plane;
  EXPECT_TRUE(back.vertical);
  EXPECT_GT(back.normal.dot(Eigen::Vector3f(0.0f, 0.0f, -1.0f)), 0.999f);
  EXPECT_NEAR(back.HeightOf({-0.2f, 0.1f, 1.0f}), 0.0f, 1e-3f);
  EXPECT_GE(back.inliers, 60u * 80u);
}

// A wall 2.5 m away facing the camera (normal -z), 100 x 80 cells 2 cm apart, its depths
// perturbed by `depth_of(row, col, noise)`, noise a fixed pseudo-random value in [-1, 1].
template <typename DepthOf>
CellGrid WallCells(DepthOf depth_of) {
  CellGrid g = EmptyGrid(100, 80);
  uint32_t state = 12345u;
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      state = state * 1664525u + 1013904223u;
      const float noise = static_cast<float>(state >> 8) / static_cast<float>(1u << 23) - 1.0f;
      const int i = r * g.cols + c;
      g.points[i] = {0.02f * static_cast<float>(c - 50), 0.02f * static_cast<float>(r - 40),
                     depth_of(r, c, noise)};
      g.normals[i] = {0.0f, 0.0f, -1.0f};
    }
  }
  return g;
}

std::vector<int> AllCells(const CellGrid& g) {
  std::vector<int> cells(g.size());
  for (int i = 0; i < g.size(); ++i) cells[i] = i;
  return cells;
}

// The fit through both layers, as a smooth region's plane would lie: the mean depth.
float MeanDepth(const CellGrid& g) {
  double sum = 0.0;
  for (const Eigen::Vector3f& p : g.points) sum += p.z();
  return static_cast<float>(sum / g.size());
}

// A pin board (columns 20-69, rows 10-49: 1 m x 0.8 m) 1.5 cm in front of its wall, cell
// noise +-4 mm: the board's cells are the front layer, whatever the fit between the two.
TEST(FrontLayer, APinBoardIsTheFrontLayerOfItsWall) {
  auto on_board = [](int r, int c) { return c >= 20 && c < 70 && r >= 10 && r < 50; };
  const CellGrid g = WallCells([&](int r, int c, float noise) {
    return 2.5f - (on_board(r, c) ? 0.015f : 0.0f) + 0.004f * noise;
  });
  const Eigen::Vector3f normal(0.0f, 0.0f, -1.0f);  // towards the camera: n·p + d > 0 in front
  const std::vector<int> front = FrontLayer(g, AllCells(g), normal, MeanDepth(g), 50, 0.1);
  ASSERT_EQ(front.size(), 50u * 40u);
  for (int c : front) EXPECT_TRUE(on_board(c / g.cols, c % g.cols)) << c;
  EXPECT_TRUE(std::is_sorted(front.begin(), front.end()));
  // Too small a board (0.1 m² needs 250 cells here), or too few cells, is no layer.
  EXPECT_TRUE(FrontLayer(g, AllCells(g), normal, MeanDepth(g), 50, 0.9).empty());
  EXPECT_TRUE(FrontLayer(g, AllCells(g), normal, MeanDepth(g), 2001, 0.1).empty());
}

// One noisy plane splits anywhere at about 2.7 of its spread, and a plane fitted with a tilt
// (its residuals spread evenly) at about 3.5 but leaves no valley: neither has two layers. Nor
// do two layers only 6 mm apart.
TEST(FrontLayer, OneNoisyOrTiltedPlaneOrAThinPosterIsNoLayer) {
  const Eigen::Vector3f normal(0.0f, 0.0f, -1.0f);
  const CellGrid noisy = WallCells([](int, int, float noise) { return 2.5f + 0.02f * noise; });
  EXPECT_TRUE(FrontLayer(noisy, AllCells(noisy), normal, MeanDepth(noisy), 50, 0.1).empty());
  const CellGrid tilted = WallCells([](int, int c, float noise) {
    return 2.5f + 0.0008f * static_cast<float>(c - 50) + 0.001f * noise;
  });
  EXPECT_TRUE(FrontLayer(tilted, AllCells(tilted), normal, MeanDepth(tilted), 50, 0.1).empty());
  const CellGrid poster = WallCells([](int r, int c, float noise) {
    return 2.5f - (c >= 20 && c < 70 && r >= 10 && r < 50 ? 0.006f : 0.0f) + 0.0005f * noise;
  });
  EXPECT_TRUE(FrontLayer(poster, AllCells(poster), normal, MeanDepth(poster), 50, 0.1).empty());
}

// Colours each cell: `front_lab` where `on_front`, `back_lab` elsewhere.
template <typename OnFront>
void Paint(CellGrid& g, OnFront on_front, const Eigen::Vector3f& front_lab,
           const Eigen::Vector3f& back_lab) {
  for (int i = 0; i < g.size(); ++i) {
    g.lab[i] = on_front(i / g.cols, i % g.cols) ? front_lab : back_lab;
  }
}

const Eigen::Vector3f kNotepadBrown(35.0f, 15.0f, 27.0f);  // L*a*b*
const Eigen::Vector3f kCork(53.0f, 11.0f, 32.0f);

// One segment of a wall's cells: a brown notepad (columns 40-59, rows 20-39) 1.3 cm in front
// of a cork board the plane search missed, cell noise +-2 mm. The notepad becomes a segment of
// its own, bounded by the step; the board around it goes on under it. In one colour, the two
// are faces of one thing (a monitor's neck on its back panel).
TEST(SplitStackedLayers, ANotepadOnAMissedBoardIsASegmentOfItsOwn) {
  auto on_notepad = [](int r, int c) { return c >= 40 && c < 60 && r >= 20 && r < 40; };
  CellGrid g = WallCells([&](int r, int c, float noise) {
    return 2.5f - (on_notepad(r, c) ? 0.013f : 0.0f) + 0.002f * noise;
  });
  const SegmentationOptions options;  // candidates of 300 pixels: 18 cells of 4 x 4
  const std::vector<int> off_planes(g.size(), -1);
  std::vector<int32_t> labels(g.size(), 0);
  std::vector<int32_t> stacked;
  Paint(g, on_notepad, kCork, kCork);
  EXPECT_EQ(SplitStackedLayers(g, options, off_planes, {}, labels, 1, stacked), 1);
  EXPECT_EQ(std::count(labels.begin(), labels.end(), 0), g.size());
  Paint(g, on_notepad, kNotepadBrown, kCork);
  ASSERT_EQ(SplitStackedLayers(g, options, off_planes, {}, labels, 1, stacked), 2);
  const int32_t notepad = labels[30 * g.cols + 50];
  const int32_t board = labels[0];
  ASSERT_NE(notepad, board);
  for (int i = 0; i < g.size(); ++i) {
    const bool front = on_notepad(i / g.cols, i % g.cols);
    EXPECT_EQ(labels[i], front ? notepad : board) << i;
    EXPECT_EQ(stacked[i], front ? 1 : 0) << i;
  }
  // The step bounds the notepad all round; without it, the edge is a smooth continuation.
  const std::vector<CellKind> kind(g.size(), CellKind::kFree);
  EXPECT_FLOAT_EQ(OutlineSeparation(g, labels, 2, kind, 0.97f, &stacked)[notepad], 1.0f);
  EXPECT_FLOAT_EQ(OutlineSeparation(g, labels, 2, kind, 0.97f)[notepad], 0.0f);
  // The board's edge to the notepad hides what lies under it: out of its outline, which is
  // then the image border only.
  EXPECT_FLOAT_EQ(OutlineSeparation(g, labels, 2, kind, 0.97f, &stacked)[board], 0.0f);
}

// The same notepad and the board round it (columns 30-69, rows 10-49) as one segment, the
// wall's plane taking the cells around them: the board goes on into a support parallel to it
// and is no segment; beside a plane at right angles it stays one.
TEST(SplitStackedLayers, ABoardPieceThatGoesOnIntoItsWallIsNoSegment) {
  auto on_notepad = [](int r, int c) { return c >= 40 && c < 60 && r >= 20 && r < 40; };
  auto in_segment = [](int r, int c) { return c >= 30 && c < 70 && r >= 10 && r < 50; };
  CellGrid g = WallCells([&](int r, int c, float noise) {
    return 2.5f - (on_notepad(r, c) ? 0.013f : 0.0f) + 0.002f * noise;
  });
  Paint(g, on_notepad, kNotepadBrown, kCork);
  std::vector<int> on_wall(g.size(), -1);
  std::vector<int32_t> segment(g.size(), kNoLabel);
  for (int i = 0; i < g.size(); ++i) {
    (in_segment(i / g.cols, i % g.cols) ? segment[i] : on_wall[i]) = 0;
  }
  std::vector<DetectedPlane> wall(1);
  wall[0].plane.normal = {0.0f, 0.0f, -1.0f};
  wall[0].plane.vertical = true;
  const SegmentationOptions options;
  std::vector<int32_t> stacked;
  std::vector<int32_t> labels = segment;
  ASSERT_EQ(SplitStackedLayers(g, options, on_wall, wall, labels, 1, stacked), 1);
  for (int i = 0; i < g.size(); ++i) {
    EXPECT_EQ(labels[i], on_notepad(i / g.cols, i % g.cols) ? 0 : kNoLabel) << i;
  }
  const std::vector<CellKind> kind(g.size(), CellKind::kFree);
  EXPECT_FLOAT_EQ(OutlineSeparation(g, labels, 1, kind, 0.97f, &stacked)[0], 1.0f);

  wall[0].plane.normal = {1.0f, 0.0f, 0.0f};  // a side wall
  labels = segment;
  EXPECT_EQ(SplitStackedLayers(g, options, on_wall, wall, labels, 1, stacked), 2);
}

// A notepad (columns 40-59, rows 20-39) on a board (columns 20-79, rows 10-69) on a wall, all
// one segment: the wall parts from the board and the notepad first, then the board from the
// notepad.
TEST(SplitStackedLayers, ANotepadOnABoardOnAWallIsThreeSegments) {
  auto on_notepad = [](int r, int c) { return c >= 40 && c < 60 && r >= 20 && r < 40; };
  auto on_board = [](int r, int c) { return c >= 20 && c < 80 && r >= 10 && r < 70; };
  CellGrid g = WallCells([&](int r, int c, float noise) {
    return 2.5f - (on_board(r, c) ? 0.015f : 0.0f) - (on_notepad(r, c) ? 0.013f : 0.0f) +
           0.002f * noise;
  });
  const Eigen::Vector3f wall_white(90.0f, 0.0f, 2.0f);
  for (int i = 0; i < g.size(); ++i) {
    const int r = i / g.cols, c = i % g.cols;
    g.lab[i] = on_notepad(r, c) ? kNotepadBrown : on_board(r, c) ? kCork : wall_white;
  }
  const SegmentationOptions options;
  const std::vector<int> off_planes(g.size(), -1);
  std::vector<int32_t> labels(g.size(), 0);
  std::vector<int32_t> stacked;
  ASSERT_EQ(SplitStackedLayers(g, options, off_planes, {}, labels, 1, stacked), 3);
  const int32_t notepad = labels[30 * g.cols + 50];
  const int32_t board = labels[15 * g.cols + 25];
  const int32_t wall = labels[0];
  EXPECT_NE(notepad, board);
  EXPECT_NE(board, wall);
  EXPECT_NE(notepad, wall);
  for (int i = 0; i < g.size(); ++i) {
    const int r = i / g.cols, c = i % g.cols;
    EXPECT_EQ(labels[i], on_notepad(r, c) ? notepad : on_board(r, c) ? board : wall) << i;
  }
  const std::vector<CellKind> kind(g.size(), CellKind::kFree);
  EXPECT_FLOAT_EQ(OutlineSeparation(g, labels, 3, kind, 0.97f, &stacked)[notepad], 1.0f);
}

// A tray (columns 20-79, rows 10-69) whose rim, 5 cells wide, stands 1.5 cm in front of its
// floor: the front layer encloses the back one, and the two are one object. So is one flat
// face with noise, and two faces of a box at right angles.
TEST(SplitStackedLayers, ATraysFloorInsideItsRimAndOneFaceStayOneSegment) {
  auto in_tray = [](int r, int c) { return c >= 20 && c < 80 && r >= 10 && r < 70; };
  auto on_floor = [](int r, int c) { return c >= 25 && c < 75 && r >= 15 && r < 65; };
  CellGrid tray = WallCells([&](int r, int c, float noise) {
    return 2.5f + (on_floor(r, c) ? 0.015f : 0.0f) + 0.002f * noise;
  });
  Paint(tray, on_floor, kCork, kNotepadBrown);  // a brown rim round a light floor
  const SegmentationOptions options;
  const std::vector<int> off_planes(tray.size(), -1);
  std::vector<int32_t> labels(tray.size(), kNoLabel);
  for (int i = 0; i < tray.size(); ++i) {
    if (in_tray(i / tray.cols, i % tray.cols)) labels[i] = 0;
  }
  const std::vector<int32_t> before = labels;
  std::vector<int32_t> stacked;
  EXPECT_EQ(SplitStackedLayers(tray, options, off_planes, {}, labels, 1, stacked), 1);
  EXPECT_EQ(labels, before);
  EXPECT_EQ(std::count(stacked.begin(), stacked.end(), -1), tray.size());

  CellGrid face = WallCells([](int, int, float noise) { return 2.5f + 0.004f * noise; });
  Paint(face, [](int, int c) { return c < 50; }, kNotepadBrown, kCork);
  std::vector<int32_t> one(face.size(), 0);
  EXPECT_EQ(SplitStackedLayers(face, options, off_planes, {}, one, 1, stacked), 1);
  EXPECT_EQ(std::count(one.begin(), one.end(), 0), face.size());

  // Columns 0-49 face the camera; 50-99 are a side turned 90° away, each column 2 cm deeper.
  CellGrid box = WallCells([](int, int c, float noise) {
    return 2.5f + (c >= 50 ? 0.02f * static_cast<float>(c - 49) : 0.0f) + 0.002f * noise;
  });
  for (int i = 0; i < box.size(); ++i) {
    if (i % box.cols >= 50) box.normals[i] = {-1.0f, 0.0f, 0.0f};
  }
  Paint(box, [](int, int c) { return c < 50; }, kNotepadBrown, kCork);
  std::vector<int32_t> faces(box.size(), 0);
  EXPECT_EQ(SplitStackedLayers(box, options, off_planes, {}, faces, 1, stacked), 1);
}

TEST(SegmentCells, TheInsideOfABowlIsOneSegment) {
  // Radius 8 cm, 1.2 cm of arc per column (8.6°): across the three columns a concave edge
  // compares, the normals turn by 26°, more than concave_angle_deg.
  const CellGrid g = CylinderInside(0.08f, 0.15f);
  std::vector<int32_t> labels;
  // Columns 2-9 are one segment. The two columns at each border stay apart: there the surface
  // cannot be followed a step further, and an edge that cannot be judged stays a crease.
  EXPECT_EQ(GeometricSegments(g, &labels), 5);
  const int32_t inside = ColumnLabel(g, labels, 2);
  ASSERT_NE(inside, kNoLabel);
  for (int c = 3; c <= 9; ++c) EXPECT_EQ(ColumnLabel(g, labels, c), inside) << "column " << c;
}

TEST(SegmentCells, ATighterCurveIsACrease) {
  // Radius 3 cm, 1.2 cm per column: the normals turn by 69° across, more than a gentle curve.
  const CellGrid g = CylinderInside(0.03f, 0.4f);
  std::vector<int32_t> labels;
  EXPECT_EQ(GeometricSegments(g, &labels), 12);
}

TEST(SegmentCells, AConcaveCreaseBetweenFlatSidesSplits) {
  // Two flat faces meeting at a concave crease between columns 5 and 6, normals 40° apart.
  // Every edge whose compared columns straddle the crease is one (4|5, 5|6, 6|7), so the two
  // columns beside it come out alone, as they always did: the faces, and those two slivers.
  const float half = 20.0f * 3.14159265f / 180.0f;
  const CellGrid g = BentSurface([&](int c) { return c <= 5 ? -half : half; },
                                 [&](float, int c) {
                                   const float x = 0.012f * (static_cast<float>(c) - 5.5f);
                                   return Eigen::Vector3f(x, 0.0f, 1.0f - std::abs(x) * std::tan(half));
                                 });
  std::vector<int32_t> labels;
  EXPECT_EQ(GeometricSegments(g, &labels), 4);
  EXPECT_EQ(ColumnLabel(g, labels, 0), ColumnLabel(g, labels, 4));
  EXPECT_EQ(ColumnLabel(g, labels, 7), ColumnLabel(g, labels, 11));
  EXPECT_NE(ColumnLabel(g, labels, 0), ColumnLabel(g, labels, 11));
}

}  // namespace
}  // namespace lrod::discovery::internal
