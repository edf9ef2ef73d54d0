#include "pipeline/pipeline.h"

#include <set>

#include <gtest/gtest.h>

#include "dataset/open_dataset.h"
#include "discovery/constraints/shape3d.h"
#include "discovery/features.h"
#include "discovery/registry.h"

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
  // Features are computed first, from the world points; the local FPFH is left to RunSequence.
  for (const Candidate& c : *got) {
    EXPECT_TRUE(c.features.fpfh_1cm.empty());
    EXPECT_EQ(c.features.fpfh_1cm.voxel_size, 0.0f);
    EXPECT_FALSE(c.features.lab_histogram_6.empty());
    EXPECT_TRUE(c.features.geometry_computed);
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

// RunSequence computes the local FPFH only for candidates that can pass the node constraints,
// and only the descriptors Θ3D reads; the partial models and every counter equal those of
// candidates that had all of it from the start.
TEST(RunSequence, DeferredFpfhGivesTheSameLocalStep) {
  auto dataset = OpenDataset("sim:kitchen?minutes=0.1&seed=2&width=320&height=240");
  ASSERT_TRUE(dataset.ok()) << dataset.status();
  const PipelineOptions options;
  auto generator = discovery::CandidateGeneratorRegistry::Builtin().Create(options.candidate_generator,
                                                                           options.generator_options);
  ASSERT_TRUE(generator.ok()) << generator.status();
  auto theta = discovery::BoundExpression::Parse(options.local.expression, discovery::ConstraintRegistry::Builtin(),
                                                 options.local.constraint_options);
  ASSERT_TRUE(theta.ok()) << theta.status();
  std::vector<Candidate> deferred;
  for (;;) {
    auto next = (*dataset)->Next();
    ASSERT_TRUE(next.ok()) << next.status();
    if (!next->has_value()) break;
    const Frame& frame = **next;
    if (frame.index % 6 != 0) continue;  // one sequence of every 6th frame
    discovery::FrameContext context;
    context.frame_id = frame.index;
    auto of_frame = FrameCandidates(**generator, frame, (*dataset)->intrinsics(), context, options.features);
    ASSERT_TRUE(of_frame.ok()) << of_frame.status();
    for (Candidate& c : *of_frame) deferred.push_back(std::move(c));
  }
  std::vector<Candidate> upfront = deferred;
  for (Candidate& c : upfront) {
    discovery::ComputeFeatures(c, options.features);
    ASSERT_FALSE(c.features.fpfh_1cm.empty());
  }
  // Exactly the candidates no node conjunct rejects get the FPFH.
  ComputeNodeFeatures(deferred, *theta, options);
  size_t without = 0;
  for (const Candidate& c : deferred) {
    bool can_be_a_node = true;
    for (const auto& conjunct : theta->Conjuncts()) {
      can_be_a_node &= conjunct.NodeProbability(c, options.local.csg.p_min, nullptr) > options.local.csg.p_min;
    }
    EXPECT_EQ(c.features.fpfh_1cm.empty(), !can_be_a_node) << c.id;
    without += c.features.fpfh_1cm.empty();
  }
  ASSERT_GT(without, 0u);  // something was skipped
  ASSERT_LT(without, deferred.size());
  std::set<uint64_t> with_fpfh;
  for (const Candidate& c : deferred) {
    if (!c.features.fpfh_1cm.empty()) with_fpfh.insert(c.id);
  }

  const std::vector<Candidate> kept = deferred, full = upfront;
  auto a = RunSequence(std::move(deferred), *theta, options);
  auto b = RunSequence(std::move(upfront), *theta, options);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_FALSE(b->local.partial_models.empty());
  for (const auto& pm : b->local.partial_models) {
    for (uint64_t id : pm.candidate_ids) EXPECT_TRUE(with_fpfh.contains(id)) << id;
  }
  // The deferred sets are capped at what Θ3D reads (NodeFeatures), the upfront ones are not;
  // Θ3D answers the same on both.
  const discovery::Shape3dConstraint shape3d{discovery::Shape3dConstraint::Options{}};
  size_t capped = 0, compared = 0;
  for (size_t i = 0; i < kept.size(); ++i) {
    if (kept[i].features.fpfh_1cm.empty()) continue;
    EXPECT_LE(kept[i].features.fpfh_1cm.descriptors.size(), 128u);
    capped += full[i].features.fpfh_1cm.descriptors.size() > 128;
    for (size_t j = i + 1; j < kept.size() && j < i + 40; ++j) {
      if (kept[j].features.fpfh_1cm.empty()) continue;
      EXPECT_EQ(shape3d.EdgeProbability(kept[i], kept[j]), shape3d.EdgeProbability(full[i], full[j]))
          << kept[i].id << " " << kept[j].id;
      ++compared;
    }
  }
  EXPECT_GT(capped, 0u);
  EXPECT_GT(compared, 100u);
  EXPECT_EQ(a->local.counters.ToJson(), b->local.counters.ToJson());
  ASSERT_EQ(a->local.partial_models.size(), b->local.partial_models.size());
  for (size_t k = 0; k < a->local.partial_models.size(); ++k) {
    const auto& pa = a->local.partial_models[k];
    const auto& pb = b->local.partial_models[k];
    EXPECT_EQ(pa.id, pb.id);
    EXPECT_EQ(pa.candidate_ids, pb.candidate_ids);
    EXPECT_EQ(pa.model.points, pb.model.points);
  }
}

}  // namespace
}  // namespace lrod::pipeline
