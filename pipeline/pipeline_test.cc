#include "pipeline/pipeline.h"

#include <gtest/gtest.h>

#include "discovery/features.h"

namespace lrod::pipeline {
namespace {

using discovery::Candidate;

// Gives two candidates: one as the built-in generators make them (camera and world points),
// one with world points only.
class TwoCandidates : public discovery::CandidateGenerator {
 public:
  std::string_view name() const override { return "two"; }
  absl::StatusOr<std::vector<Candidate>> Generate(const Frame&, const CameraIntrinsics&,
                                                  const discovery::FrameContext&) const override {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = Eigen::Vector3d(0.3, -0.2, 1.1);
    pose.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    std::vector<Candidate> out(2);
    for (Candidate& c : out) {
      c.pose = pose;
      for (int i = 0; i < 400; ++i) {
        c.points_camera.emplace_back(0.001f * (i % 20), 0.001f * (i / 20), 1.0f);
        c.colors.push_back({200, 10, 10});
      }
      const Eigen::Isometry3f pose_f = pose.cast<float>();
      for (const auto& p : c.points_camera) c.points_world.push_back(pose_f * p);
    }
    out[1].id = 1;
    out[1].points_camera.clear();
    return out;
  }
};

TEST(FrameCandidates, DropsTheWorldCopyOnlyWhereCameraPointsRemain) {
  const TwoCandidates generator;
  const absl::StatusOr<std::vector<Candidate>> made = generator.Generate({}, {}, {});
  ASSERT_TRUE(made.ok());
  const absl::StatusOr<std::vector<Candidate>> got =
      FrameCandidates(generator, Frame{}, CameraIntrinsics{}, {}, discovery::FeatureOptions::Local());
  ASSERT_TRUE(got.ok()) << got.status();
  ASSERT_EQ(got->size(), 2u);
  // Features are computed first, from the world points.
  for (const Candidate& c : *got) {
    EXPECT_FALSE(c.features.fpfh_1cm.empty());
    EXPECT_FALSE(c.features.lab_histogram_6.empty());
  }
  const Candidate& both = (*got)[0];
  EXPECT_TRUE(both.points_world.empty());
  EXPECT_EQ(both.points_camera, (*made)[0].points_camera);
  std::vector<Eigen::Vector3f> scratch;
  EXPECT_EQ(discovery::WorldPoints(both, scratch), (*made)[0].points_world);
  // World points only: nothing to recompute them from, so they stay.
  const Candidate& world_only = (*got)[1];
  EXPECT_EQ(world_only.points_world, (*made)[1].points_world);
}

}  // namespace
}  // namespace lrod::pipeline
