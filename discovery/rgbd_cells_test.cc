#include "discovery/rgbd_cells.h"

#include <vector>

#include <gtest/gtest.h>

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

PotScene Scene(float far_low, float far_high) {
  PotScene s;
  CellGrid& g = s.grid;
  g.step = 4;
  g.cols = 10;
  g.rows = 6;
  g.width = 40;
  g.height = 24;
  g.fx = g.fy = 525.0f;
  g.depth_noise = 0.005f;
  g.depth_step_ratio = 0.005f;
  const int n = g.size();
  g.points.assign(n, Eigen::Vector3f::Zero());
  g.normals.assign(n, Eigen::Vector3f::Zero());
  g.lab.assign(n, Eigen::Vector3f::Zero());
  g.pixel_count.assign(n, 16);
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

}  // namespace
}  // namespace lrod::discovery::internal
