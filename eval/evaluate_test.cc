#include "eval/evaluate.h"

#include <algorithm>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace lrod::eval {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using results::RunResults;

// A 120x80 camera with 100 px focal length: at 1 m depth a pixel is 1 cm, one voxel.
constexpr int kWidth = 120;
constexpr int kHeight = 80;

CameraIntrinsics Camera() {
  CameraIntrinsics k;
  k.fx = k.fy = 100.0;
  k.cx = 59.5;
  k.cy = 39.5;
  k.width = kWidth;
  k.height = kHeight;
  return k;
}

struct Rect {
  int c0, r0, c1, r1;  // columns [c0, c1), rows [r0, r1)
};

std::vector<uint32_t> Pixels(std::initializer_list<Rect> rects) {
  std::vector<uint32_t> out;
  for (const Rect& r : rects) {
    for (int v = r.r0; v < r.r1; ++v) {
      for (int u = r.c0; u < r.c1; ++u) out.push_back(static_cast<uint32_t>(v * kWidth + u));
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// The standard scene, the same in every frame: three 40x25 objects side by side on a wall at
// 1 m (ids 1 and 2 in the ground truth, 3 a chair that is not), and object 4 with 10 pixels only.
constexpr Rect kObject1{0, 0, 40, 25};
constexpr Rect kObject2{40, 0, 80, 25};
constexpr Rect kObject3{80, 0, 120, 25};
constexpr Rect kObject4{0, 70, 5, 72};
constexpr Rect kBackground{0, 40, 40, 50};

Frame MakeFrame(uint64_t index, std::vector<std::pair<Rect, uint16_t>> objects,
                const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity()) {
  Frame f;
  f.index = index;
  f.timestamp = 10.0 + 0.5 * static_cast<double>(index);
  f.color = cv::Mat(kHeight, kWidth, CV_8UC3, cv::Scalar(0, 0, 0));
  f.depth = cv::Mat(kHeight, kWidth, CV_32FC1, cv::Scalar(1.0f));
  f.labels = cv::Mat(kHeight, kWidth, CV_16UC1, cv::Scalar(0));
  for (const auto& [r, id] : objects) {
    f.labels(cv::Rect(r.c0, r.r0, r.c1 - r.c0, r.r1 - r.r0)).setTo(cv::Scalar(id));
  }
  f.ground_truth_pose = pose;
  f.pose = pose;
  f.source = absl::StrCat("fake frame ", index);
  return f;
}

Frame SceneFrame(uint64_t index) {
  return MakeFrame(index, {{kObject1, 1}, {kObject2, 2}, {kObject3, 3}, {kObject4, 4}});
}

class FakeDataset : public Dataset {
 public:
  FakeDataset(std::vector<Frame> frames, std::optional<std::vector<GroundTruthObject>> objects)
      : frames_(std::move(frames)), objects_(std::move(objects)) {}
  const CameraIntrinsics& intrinsics() const override { return camera_; }
  absl::StatusOr<std::optional<Frame>> Next() override {
    if (next_ >= frames_.size()) return std::optional<Frame>();
    return std::optional<Frame>(frames_[next_++]);
  }
  std::optional<size_t> size_hint() const override { return frames_.size(); }
  std::string description() const override { return "fake dataset"; }
  absl::StatusOr<std::vector<GroundTruthObject>> GroundTruthObjects() const override {
    if (!objects_) return absl::NotFoundError("fake dataset has no object list");
    return *objects_;
  }

 private:
  CameraIntrinsics camera_ = Camera();
  std::vector<Frame> frames_;
  std::optional<std::vector<GroundTruthObject>> objects_;
  size_t next_ = 0;
};

std::vector<GroundTruthObject> SceneObjects() {
  auto object = [](uint32_t id, const char* name, bool in_gt) {
    GroundTruthObject o;
    o.id = id;
    o.name = name;
    o.in_gt = in_gt;
    return o;
  };
  // 5 is listed but never in view.
  return {object(1, "mug", true), object(2, "box", true), object(3, "chair", false),
          object(4, "pen", true), object(5, "ghost", true)};
}

FakeDataset Scene(size_t frames = 6) {
  std::vector<Frame> f;
  for (size_t i = 0; i < frames; ++i) f.push_back(SceneFrame(i));
  return FakeDataset(std::move(f), SceneObjects());
}

// Builds results over kept frames 0..n-1 with models of candidates.
class ResultsBuilder {
 public:
  explicit ResultsBuilder(size_t frames = 6) {
    for (size_t i = 0; i < frames; ++i) {
      r_.frames.push_back({i, 10.0 + 0.5 * static_cast<double>(i), 0});
    }
  }
  // A model whose members are (frame, mask) pairs.
  ResultsBuilder& Model(uint64_t id, std::vector<std::pair<uint64_t, std::vector<uint32_t>>> members) {
    results::ObjectRecord o;
    o.id = id;
    o.partial_models = 1;
    for (auto& [frame, pixels] : members) {
      o.candidate_ids.push_back(Candidate(frame, std::move(pixels), id));
    }
    r_.objects.push_back(o);
    return *this;
  }
  uint64_t Candidate(uint64_t frame, std::vector<uint32_t> pixels, std::optional<uint64_t> object) {
    results::CandidateRecord c;
    c.id = next_candidate_++;
    c.frame_index = frame;
    c.timestamp = r_.frames[frame].timestamp;
    c.image_width = kWidth;
    c.image_height = kHeight;
    c.pixels = std::move(pixels);
    c.object_id = object;
    r_.candidates.push_back(std::move(c));
    return r_.candidates.back().id;
  }
  RunResults Build() const { return r_; }

 private:
  RunResults r_;
  uint64_t next_candidate_ = 1;
};

EvalReport MustEvaluate(Dataset& gt, const RunResults& r, const EvalOptions& o = {}) {
  absl::StatusOr<EvalReport> report = Evaluate(gt, r, o);
  EXPECT_TRUE(report.ok()) << report.status();
  return report.ok() ? *report : EvalReport{};
}

const ModelEvaluation& ModelById(const EvalReport& r, uint64_t id) {
  for (const ModelEvaluation& m : r.per_model) {
    if (m.model_id == id) return m;
  }
  ADD_FAILURE() << "no model " << id;
  static ModelEvaluation none;
  return none;
}

const ObjectEvaluation& ObjectById(const EvalReport& r, uint32_t id) {
  for (const ObjectEvaluation& o : r.per_object) {
    if (o.id == id) return o;
  }
  ADD_FAILURE() << "no object " << id;
  static ObjectEvaluation none;
  return none;
}

TEST(Evaluate, AllCorrectGivesPrecisionAndRecallOne) {
  FakeDataset gt = Scene();
  const RunResults r = ResultsBuilder()
                           .Model(100, {{0, Pixels({kObject1})}, {1, Pixels({kObject1})}})
                           .Model(200, {{0, Pixels({kObject2})}, {1, Pixels({kObject2})},
                                        {2, Pixels({kObject2})}})
                           .Build();
  const EvalReport report = MustEvaluate(gt, r);
  EXPECT_EQ(report.models, 2u);
  EXPECT_EQ(report.correct, 2u);
  EXPECT_EQ(report.invalid, 0u);
  EXPECT_EQ(report.gt_objects, 2u);         // 1 and 2; 4 is too small, 5 never seen, 3 not in gt
  EXPECT_EQ(report.gt_objects_listed, 4u);  // 1, 2, 4, 5
  EXPECT_DOUBLE_EQ(report.precision, 1.0);
  EXPECT_DOUBLE_EQ(report.recall, 1.0);
  EXPECT_DOUBLE_EQ(report.candidate_purity, 1.0);
  EXPECT_DOUBLE_EQ(report.group_purity, 1.0);
  EXPECT_DOUBLE_EQ(report.candidate_recall, 1.0);
  EXPECT_EQ(report.frames_read, 6u);
  EXPECT_EQ(report.kept_frames, 6u);
  const ModelEvaluation& m = ModelById(report, 100);
  EXPECT_EQ(m.object, 1u);
  EXPECT_DOUBLE_EQ(m.coverage, 1.0);
  EXPECT_EQ(m.category, ModelCategory::kCorrect);
  EXPECT_EQ(ObjectById(report, 1).status, ObjectStatus::kFound);
  EXPECT_EQ(ObjectById(report, 1).visible_voxels, 1000u);  // 40x25 pixels of 1 cm
  EXPECT_THAT(ObjectById(report, 2).passing_models, ElementsAre(200u));
  EXPECT_EQ(ObjectById(report, 4).status, ObjectStatus::kNotVisible);
  EXPECT_EQ(ObjectById(report, 4).max_frame_pixels, 10u);
  EXPECT_EQ(ObjectById(report, 5).status, ObjectStatus::kNotVisible);
  EXPECT_FALSE(ObjectById(report, 5).counts_for_recall);
  EXPECT_EQ(ObjectById(report, 3).status, ObjectStatus::kMissed);
  // Curve: t = 2 (both models) and t = 3 (model 200 only: recall 1/2, F1 2/3).
  ASSERT_EQ(report.pr_curve.size(), 2u);
  EXPECT_DOUBLE_EQ(report.pr_curve[1].recall, 0.5);
  EXPECT_DOUBLE_EQ(report.avg_f1, (1.0 + 2.0 / 3.0) / 2.0);
}

TEST(Evaluate, ObjectNotInGroundTruthMakesAValidModel) {
  FakeDataset gt = Scene();
  const RunResults r = ResultsBuilder()
                           .Model(300, {{0, Pixels({kObject3})}, {3, Pixels({kObject3})}})
                           .Build();
  const EvalReport report = MustEvaluate(gt, r);
  EXPECT_EQ(ModelById(report, 300).category, ModelCategory::kValid);
  EXPECT_FALSE(ModelById(report, 300).object_in_gt);
  EXPECT_EQ(report.valid, 1u);
  EXPECT_DOUBLE_EQ(report.precision, 1.0);  // valid models count for precision
  EXPECT_DOUBLE_EQ(report.recall, 0.0);     // ... not for recall
  EXPECT_EQ(ObjectById(report, 3).status, ObjectStatus::kFound);
  EXPECT_FALSE(ObjectById(report, 3).counts_for_recall);
}

TEST(Evaluate, TwoObjectsMergedIntoOneModelAreInvalid) {
  FakeDataset gt = Scene();
  const RunResults r =
      ResultsBuilder()
          .Model(100, {{0, Pixels({kObject1})}, {1, Pixels({kObject1})}, {2, Pixels({kObject2})}})
          // One candidate whose mask straddles objects 1 and 2 half and half: impure.
          .Model(101, {{3, Pixels({{20, 0, 60, 25}})}})
          .Build();
  const EvalReport report = MustEvaluate(gt, r);
  const ModelEvaluation& merged = ModelById(report, 100);
  EXPECT_EQ(merged.pure_candidates, 3u);
  EXPECT_EQ(merged.object, 1u);
  EXPECT_DOUBLE_EQ(merged.group_purity, 2.0 / 3.0);
  EXPECT_EQ(merged.category, ModelCategory::kInvalid);
  EXPECT_THAT(merged.reason, HasSubstr("group purity 0.667 < 1.000"));
  const ModelEvaluation& straddling = ModelById(report, 101);
  EXPECT_EQ(straddling.pure_candidates, 0u);
  EXPECT_FALSE(straddling.object.has_value());
  EXPECT_EQ(straddling.category, ModelCategory::kInvalid);
  EXPECT_THAT(straddling.reason, HasSubstr("candidate purity 0.000"));
  EXPECT_EQ(report.invalid, 2u);
  EXPECT_DOUBLE_EQ(report.precision, 0.0);
  EXPECT_DOUBLE_EQ(report.recall, 0.0);
  EXPECT_DOUBLE_EQ(report.group_purity, (2.0 / 3.0 + 0.0) / 2.0);
  EXPECT_DOUBLE_EQ(report.candidate_purity, 3.0 / 4.0);
  EXPECT_EQ(ObjectById(report, 1).status, ObjectStatus::kMerged);
  EXPECT_EQ(ObjectById(report, 2).status, ObjectStatus::kMerged);
  EXPECT_THAT(ObjectById(report, 2).shared_models, ElementsAre(100u));
}

// The paper's reading ([7]): precision counts every correct or valid model, recall counts each
// ground-truth object once however many correct models it has.
TEST(Evaluate, SplitObjectCountsTwiceForPrecisionOnceForRecall) {
  FakeDataset gt = Scene();
  const RunResults r = ResultsBuilder()
                           .Model(100, {{0, Pixels({kObject1})}, {1, Pixels({kObject1})}})
                           .Model(101, {{2, Pixels({kObject1})}, {3, Pixels({kObject1})}})
                           .Build();
  const EvalReport report = MustEvaluate(gt, r);
  EXPECT_EQ(report.correct, 2u);
  EXPECT_DOUBLE_EQ(report.precision, 1.0);
  EXPECT_DOUBLE_EQ(report.recall, 0.5);  // object 1 of {1, 2}, once
  EXPECT_EQ(report.pr_curve.front().unique_correct_objects, 1u);
  EXPECT_EQ(ObjectById(report, 1).status, ObjectStatus::kSplit);
  EXPECT_THAT(ObjectById(report, 1).passing_models, ElementsAre(100u, 101u));
}

// Voxels compared exactly: the tests on planar walls with no depth noise need no tolerance.
EvalOptions Exact() {
  EvalOptions o;
  o.coverage_tolerance_voxels = 0;
  o.depth_noise_base = 0;
  o.depth_noise_per_m2 = 0;
  return o;
}

TEST(Evaluate, SplitHalfThatCoversTooLittleIsInvalidByThreeDPurity) {
  FakeDataset gt = Scene();
  const RunResults r = ResultsBuilder()
                           .Model(100, {{0, Pixels({kObject1})}, {1, Pixels({kObject1})}})
                           .Model(101, {{2, Pixels({{0, 0, 20, 25}})}, {3, Pixels({{0, 0, 20, 25}})}})
                           .Build();
  const EvalReport report = MustEvaluate(gt, r, Exact());
  const ModelEvaluation& half = ModelById(report, 101);
  EXPECT_DOUBLE_EQ(half.candidate_purity, 1.0);
  EXPECT_DOUBLE_EQ(half.group_purity, 1.0);
  EXPECT_DOUBLE_EQ(half.coverage, 0.5);
  EXPECT_EQ(half.category, ModelCategory::kInvalid);
  EXPECT_THAT(half.reason, HasSubstr("3D purity"));
  EXPECT_DOUBLE_EQ(report.precision, 0.5);
  EXPECT_EQ(ObjectById(report, 1).status, ObjectStatus::kFound);
}

TEST(Evaluate, EightyPercentIsNotPureEightyPointOneIs) {
  FakeDataset gt = Scene();
  ResultsBuilder b;
  // 800 pixels on object 1 and 200 on the background: exactly 80%, not pure.
  b.Model(10, {{0, Pixels({{0, 0, 40, 20}, {0, 40, 40, 45}})}});
  // 801 on object 1 and 199 on the background: 80.1%, pure; and it covers 801 of the 1000
  // surface voxels of object 1: 80.1%, 3D pure. Correct.
  std::vector<uint32_t> p801 = Pixels({{0, 0, 40, 20}, {0, 20, 1, 21}, {0, 40, 40, 45}});
  p801.pop_back();
  ASSERT_EQ(p801.size(), 1000u);
  b.Model(11, {{1, p801}});
  // 800 pixels, all on object 2: pure, but covers exactly 80% of it: not 3D pure.
  b.Model(20, {{0, Pixels({{40, 0, 80, 20}})}});
  // Four pure candidates of object 2 and one of background: 4/5 = 80% pure, not enough.
  b.Model(21, {{1, Pixels({kObject2})}, {2, Pixels({kObject2})}, {3, Pixels({kObject2})},
               {4, Pixels({kObject2})}, {5, Pixels({kBackground})}});
  // Five of six (83%) is enough: valid (object 3 is not in the ground truth).
  b.Model(30, {{0, Pixels({kObject3})}, {1, Pixels({kObject3})}, {2, Pixels({kObject3})},
               {3, Pixels({kObject3})}, {4, Pixels({kObject3})}, {5, Pixels({kBackground})}});
  const EvalReport report = MustEvaluate(gt, b.Build(), Exact());
  EXPECT_EQ(ModelById(report, 10).pure_candidates, 0u);
  EXPECT_EQ(ModelById(report, 10).category, ModelCategory::kInvalid);
  EXPECT_EQ(ModelById(report, 11).pure_candidates, 1u);
  EXPECT_DOUBLE_EQ(ModelById(report, 11).coverage, 0.801);
  EXPECT_EQ(ModelById(report, 11).category, ModelCategory::kCorrect);
  EXPECT_DOUBLE_EQ(ModelById(report, 20).coverage, 0.8);
  EXPECT_EQ(ModelById(report, 20).category, ModelCategory::kInvalid);
  EXPECT_THAT(ModelById(report, 20).reason, HasSubstr("covers 0.800 <= 0.800"));
  EXPECT_DOUBLE_EQ(ModelById(report, 21).candidate_purity, 0.8);
  EXPECT_EQ(ModelById(report, 21).category, ModelCategory::kInvalid);
  EXPECT_THAT(ModelById(report, 21).reason, HasSubstr("candidate purity 0.800 <= 0.800"));
  EXPECT_EQ(ModelById(report, 30).category, ModelCategory::kValid);
  EXPECT_EQ(report.candidates, 14u);
  EXPECT_EQ(report.pure_candidates, 11u);
  EXPECT_EQ(ObjectById(report, 2).status, ObjectStatus::kMissed);
  EXPECT_DOUBLE_EQ(ObjectById(report, 2).best_coverage, 1.0);
}

// Visible surface and coverage are measured in the ground-truth world frame: a second view from
// 20 cm to the right sees the same 1000 voxels, so a model made from that view alone covers all.
TEST(Evaluate, SurfacesAreBackProjectedWithTheGroundTruthPose) {
  Eigen::Isometry3d moved = Eigen::Isometry3d::Identity();
  moved.translation() = Eigen::Vector3d(0.2, 0.0, 0.0);
  // The object spans columns 40-79 from the origin; from x = +0.2 m it appears 20 columns left.
  std::vector<Frame> frames = {MakeFrame(0, {{{40, 0, 80, 25}, 1}}),
                               MakeFrame(1, {{{20, 0, 60, 25}, 1}}, moved)};
  FakeDataset gt(std::move(frames), SceneObjects());
  const RunResults r = ResultsBuilder(2).Model(7, {{1, Pixels({{20, 0, 60, 25}})}}).Build();
  const EvalReport report = MustEvaluate(gt, r);
  EXPECT_EQ(ObjectById(report, 1).visible_voxels, 1000u);
  EXPECT_DOUBLE_EQ(ModelById(report, 7).coverage, 1.0);
  EXPECT_EQ(ModelById(report, 7).category, ModelCategory::kCorrect);
}

// Depth noise puts the same wall at 1.005 m in one view and 1.015 m in the other: two layers
// of voxels. A model from one view covers half of them exactly, all of them with the default
// tolerance of one voxel; the tolerance also widens a partial cover by a one-voxel rim.
TEST(Evaluate, CoverageToleranceAbsorbsDepthNoise) {
  std::vector<Frame> frames = {SceneFrame(0), SceneFrame(1)};
  frames[0].depth.setTo(cv::Scalar(1.005f));
  frames[1].depth.setTo(cv::Scalar(1.015f));
  const RunResults r = ResultsBuilder(2)
                           .Model(1, {{0, Pixels({kObject1})}})
                           .Model(2, {{0, Pixels({{40, 0, 60, 25}})}})
                           .Build();
  FakeDataset exact_gt(frames, SceneObjects());
  const EvalReport exact = MustEvaluate(exact_gt, r, Exact());
  EXPECT_GE(ObjectById(exact, 1).visible_voxels, 1900u);
  EXPECT_LE(ModelById(exact, 1).coverage, 0.55);
  EXPECT_EQ(ModelById(exact, 1).category, ModelCategory::kInvalid);
  FakeDataset tolerant_gt(frames, SceneObjects());
  const EvalReport tolerant = MustEvaluate(tolerant_gt, r);
  EXPECT_DOUBLE_EQ(ModelById(tolerant, 1).coverage, 1.0);
  EXPECT_EQ(ModelById(tolerant, 1).category, ModelCategory::kCorrect);
  // Columns 40-59 of object 2 (40-79) plus the rim, column 60: 21 of 40 columns.
  EXPECT_GT(ModelById(tolerant, 2).coverage, 0.5);
  EXPECT_LT(ModelById(tolerant, 2).coverage, 0.6);
}

// Object 1 seen once from 1 m (frame 0) and six times from 3 m (frames 1-6, camera 2 m further
// back), where depth noise puts the same wall 2.5 to 4.5 cm in front of or behind it: 6 x 112
// voxels off the surface. The model of the near view gathered all of the object, yet with a
// fixed one-voxel slack the far views' noise shell leaves it at 60%; with the slack of the
// sensor's noise at 3 m (3 sigma = 4.35 cm: 5 voxels) it covers everything.
TEST(Evaluate, FarViewsGetTheSlackOfTheirDepthNoise) {
  std::vector<Frame> frames = {MakeFrame(0, {{kObject1, 1}})};
  Eigen::Isometry3d back = Eigen::Isometry3d::Identity();
  back.translation() = Eigen::Vector3d(0.0, 0.0, -2.0);
  const std::vector<float> offsets = {-0.045f, -0.035f, -0.025f, 0.025f, 0.035f, 0.045f};
  for (size_t i = 0; i < offsets.size(); ++i) {
    // Object 1 spans x in [-0.595, -0.205], y in [-0.395, -0.155] on the wall at z = 1: from
    // 3 m that is columns 40-53 and rows 27-34.
    Frame f = MakeFrame(i + 1, {{{40, 27, 54, 35}, 1}}, back);
    f.depth.setTo(cv::Scalar(3.0f + offsets[i]));
    frames.push_back(std::move(f));
  }
  const RunResults r = ResultsBuilder(7).Model(1, {{0, Pixels({kObject1})}}).Build();
  EvalOptions fixed;
  fixed.depth_noise_base = 0;
  fixed.depth_noise_per_m2 = 0;
  FakeDataset fixed_gt(frames, SceneObjects());
  const EvalReport without = MustEvaluate(fixed_gt, r, fixed);
  EXPECT_EQ(ObjectById(without, 1).visible_voxels, 1000u + 6u * 112u);
  EXPECT_NEAR(ModelById(without, 1).coverage, 1000.0 / 1672.0, 0.01);
  EXPECT_EQ(ModelById(without, 1).category, ModelCategory::kInvalid);
  FakeDataset noisy_gt(frames, SceneObjects());
  const EvalReport with = MustEvaluate(noisy_gt, r);
  EXPECT_DOUBLE_EQ(ModelById(with, 1).coverage, 1.0);
  EXPECT_EQ(ModelById(with, 1).category, ModelCategory::kCorrect);
  // The slack stops at max_coverage_tolerance_voxels: capped at one voxel, it is the fixed one.
  EvalOptions capped;
  capped.max_coverage_tolerance_voxels = 1;
  FakeDataset capped_gt(frames, SceneObjects());
  EXPECT_NEAR(ModelById(MustEvaluate(capped_gt, r, capped), 1).coverage, 1000.0 / 1672.0, 0.01);
}

TEST(Evaluate, OnlyKeptFramesDefineTheVisibleSurface) {
  // Frame 1 (not kept) shows 20 more columns of object 1; the surface is that of frame 0 only.
  std::vector<Frame> frames = {MakeFrame(0, {{{0, 0, 40, 25}, 1}}),
                               MakeFrame(1, {{{0, 0, 60, 25}, 1}})};
  FakeDataset gt(std::move(frames), SceneObjects());
  RunResults r = ResultsBuilder(1).Model(7, {{0, Pixels({kObject1})}}).Build();
  const EvalReport report = MustEvaluate(gt, r);
  EXPECT_EQ(report.frames_read, 2u);
  EXPECT_EQ(ObjectById(report, 1).visible_voxels, 1000u);
  EXPECT_EQ(ObjectById(report, 1).max_frame_pixels, 1500u);  // from frame 1
  EXPECT_EQ(ModelById(report, 7).category, ModelCategory::kCorrect);
}

TEST(Evaluate, WithoutAnObjectListEveryLabelIsAGroundTruthObject) {
  std::vector<Frame> frames;
  for (uint64_t i = 0; i < 2; ++i) frames.push_back(SceneFrame(i));
  FakeDataset gt(std::move(frames), std::nullopt);
  const RunResults r = ResultsBuilder(2).Model(300, {{0, Pixels({kObject3})}}).Build();
  const EvalReport report = MustEvaluate(gt, r);
  EXPECT_EQ(ModelById(report, 300).category, ModelCategory::kCorrect);
  EXPECT_EQ(report.gt_objects, 3u);  // labels 1, 2, 3; 4 has only 10 pixels
  EXPECT_EQ(report.gt_objects_listed, 4u);
  EXPECT_EQ(ObjectById(report, 3).name, "label 3");
}

TEST(PrCurve, PointsAndAverageF1ByHand) {
  auto model = [](size_t size, ModelCategory c, std::optional<uint32_t> object) {
    ModelEvaluation m;
    m.cluster_size = size;
    m.category = c;
    m.object = object;
    return m;
  };
  const std::vector<ModelEvaluation> models = {
      model(5, ModelCategory::kCorrect, 1), model(3, ModelCategory::kCorrect, 2),
      model(2, ModelCategory::kInvalid, 1), model(1, ModelCategory::kValid, 9),
      model(1, ModelCategory::kInvalid, std::nullopt)};
  const std::vector<PrPoint> curve = PrCurve(models, 2);
  ASSERT_EQ(curve.size(), 4u);
  // t = 1: 5 models, 2 correct + 1 valid: P = 3/5, R = 2/2, F1 = 2 * 0.6 / 1.6 = 0.75.
  EXPECT_EQ(curve[0].min_cluster_size, 1u);
  EXPECT_EQ(curve[0].models, 5u);
  EXPECT_DOUBLE_EQ(curve[0].precision, 0.6);
  EXPECT_DOUBLE_EQ(curve[0].recall, 1.0);
  EXPECT_DOUBLE_EQ(curve[0].f1, 0.75);
  // t = 2: sizes 5, 3, 2: P = 2/3, R = 1, F1 = 0.8.
  EXPECT_EQ(curve[1].min_cluster_size, 2u);
  EXPECT_DOUBLE_EQ(curve[1].precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(curve[1].f1, 0.8);
  // t = 3: P = 1, R = 1.
  EXPECT_DOUBLE_EQ(curve[2].f1, 1.0);
  // t = 5: P = 1, R = 1/2, F1 = 2/3.
  EXPECT_EQ(curve[3].min_cluster_size, 5u);
  EXPECT_DOUBLE_EQ(curve[3].recall, 0.5);
  EXPECT_DOUBLE_EQ(curve[3].f1, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(AverageF1(curve), (0.75 + 0.8 + 1.0 + 2.0 / 3.0) / 4.0);
  EXPECT_DOUBLE_EQ(AverageF1({}), 0.0);
  EXPECT_TRUE(PrCurve({}, 3).empty());
}

TEST(Evaluate, HeadlineNumbersFollowTheCurve) {
  FakeDataset gt = Scene();
  const RunResults r =
      ResultsBuilder()
          .Model(1, {{0, Pixels({kObject1})}, {1, Pixels({kObject1})}, {2, Pixels({kObject1})}})
          .Model(2, {{0, Pixels({kObject2})}})
          .Model(3, {{1, Pixels({kBackground})}})
          .Build();
  const EvalReport report = MustEvaluate(gt, r);
  // t = 1: P = 2/3, R = 1; t = 3: P = 1, R = 1/2.
  ASSERT_EQ(report.pr_curve.size(), 2u);
  EXPECT_DOUBLE_EQ(report.precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(report.recall, 1.0);
  EXPECT_DOUBLE_EQ(report.max_recall, 1.0);
  EXPECT_DOUBLE_EQ(report.precision_at_max_recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(report.recall_at_precision, 0.5);
  EXPECT_DOUBLE_EQ(report.avg_f1, (0.8 + 2.0 / 3.0) / 2.0);
}

TEST(Evaluate, NoModelsGiveZerosAndAnEmptyCurve) {
  FakeDataset gt = Scene(2);
  const EvalReport report = MustEvaluate(gt, ResultsBuilder(2).Build());
  EXPECT_EQ(report.models, 0u);
  EXPECT_TRUE(report.pr_curve.empty());
  EXPECT_DOUBLE_EQ(report.precision, 0.0);
  EXPECT_DOUBLE_EQ(report.avg_f1, 0.0);
  EXPECT_EQ(ObjectById(report, 1).status, ObjectStatus::kMissed);
}

TEST(Evaluate, JsonHasTheDocumentedFields) {
  FakeDataset gt = Scene(2);
  const EvalReport report =
      MustEvaluate(gt, ResultsBuilder(2).Model(1, {{0, Pixels({kObject1})}}).Build());
  const nlohmann::json j = report.ToJson();
  for (const char* key : {"precision", "recall", "avg_f1", "correct", "valid", "invalid", "models",
                          "gt_objects", "candidate_purity", "group_purity", "pr_curve",
                          "per_object", "per_model"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  ASSERT_EQ(j["pr_curve"].size(), 1u);
  EXPECT_EQ(j["pr_curve"][0]["min_cluster_size"], 1);
  EXPECT_EQ(j["pr_curve"][0]["precision"], 1.0);
  EXPECT_EQ(j["pr_curve"][0]["recall"], 0.5);
  EXPECT_EQ(j["per_object"][0]["status"], "found");
  EXPECT_EQ(j["per_model"][0]["category"], "correct");
  const std::string summary = report.Summary();
  EXPECT_THAT(summary, HasSubstr("1 models: 1 correct, 0 valid, 0 invalid"));
  EXPECT_THAT(summary, HasSubstr("precision 1.000   recall 0.500"));
}

TEST(Evaluate, ProgressIsReportedPerFrame) {
  FakeDataset gt = Scene(3);
  std::vector<size_t> calls;
  absl::StatusOr<EvalReport> report =
      Evaluate(gt, ResultsBuilder(3).Build(), EvalOptions{},
               [&](size_t done, std::optional<size_t> total) {
                 calls.push_back(done);
                 EXPECT_EQ(total, 3u);
               });
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_THAT(calls, ElementsAre(1u, 2u, 3u));
}

TEST(Evaluate, ResultsFromAnotherDatasetAreRefused) {
  {
    FakeDataset gt = Scene(3);  // the results keep frames up to 5
    absl::Status s = Evaluate(gt, ResultsBuilder(6).Build()).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(s.message()), HasSubstr("the results keep frame 3"));
    EXPECT_THAT(std::string(s.message()), HasSubstr("fake dataset ends after 3 frames"));
  }
  {
    FakeDataset gt = Scene(3);
    RunResults r = ResultsBuilder(3).Build();
    r.frames[1].timestamp += 0.01;
    EXPECT_THAT(std::string(Evaluate(gt, r).status().message()),
                HasSubstr("frame 1 (fake frame 1): the results have it at t=10.510000 s, the "
                          "dataset at t=10.500000 s"));
  }
}

TEST(Evaluate, KeptFramesNeedLabelsAndPoses) {
  std::vector<Frame> frames = {SceneFrame(0), SceneFrame(1)};
  frames[1].labels.release();
  FakeDataset no_labels(frames, SceneObjects());
  EXPECT_THAT(std::string(Evaluate(no_labels, ResultsBuilder(2).Build()).status().message()),
              HasSubstr("frame 1 (fake frame 1) is a kept frame of the run but has no ground-truth labels"));

  frames = {SceneFrame(0)};
  frames[0].ground_truth_pose.reset();
  FakeDataset no_pose(frames, SceneObjects());
  EXPECT_THAT(std::string(Evaluate(no_pose, ResultsBuilder(1).Build()).status().message()),
              HasSubstr("has no ground-truth pose"));
  FakeDataset no_pose_allowed(frames, SceneObjects());
  EvalOptions allow;
  allow.allow_missing_pose = true;
  EXPECT_TRUE(Evaluate(no_pose_allowed, ResultsBuilder(1).Model(1, {{0, Pixels({kObject1})}}).Build(), allow).ok());
}

TEST(EvalOptions, ValidateNamesTheFieldAndJsonRoundTrips) {
  EvalOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.coverage = 1.5;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("eval.coverage must be in [0, 1]"));
  o = EvalOptions{};
  o.voxel_size = 0;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("eval.voxel_size"));
  o = EvalOptions{};
  o.min_visible_pixels = 0;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("eval.min_visible_pixels"));
  o = EvalOptions{};
  o.coverage_tolerance_voxels = -1;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("eval.coverage_tolerance_voxels"));
  o = EvalOptions{};
  o.depth_noise_per_m2 = -0.1;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("eval.depth_noise_per_m2"));
  o = EvalOptions{};
  o.coverage_tolerance_voxels = 3;
  o.max_coverage_tolerance_voxels = 2;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("eval.max_coverage_tolerance_voxels"));

  EvalOptions custom;
  custom.voxel_size = 0.005;
  custom.min_visible_pixels = 7;
  custom.allow_missing_pose = true;
  custom.coverage_tolerance_voxels = 2;
  custom.depth_noise_per_m2 = 0.003;
  custom.max_coverage_tolerance_voxels = 4;
  const EvalOptions back = nlohmann::json(custom).get<EvalOptions>();
  EXPECT_EQ(back.voxel_size, 0.005);
  EXPECT_EQ(back.min_visible_pixels, 7);
  EXPECT_TRUE(back.allow_missing_pose);
  EXPECT_EQ(back.coverage_tolerance_voxels, 2);
  EXPECT_EQ(back.depth_noise_per_m2, 0.003);
  EXPECT_EQ(back.max_coverage_tolerance_voxels, 4);
  const EvalOptions partial = nlohmann::json{{"coverage", 0.5}}.get<EvalOptions>();
  EXPECT_EQ(partial.coverage, 0.5);
  EXPECT_EQ(partial.candidate_pure_share, 0.8);
}

}  // namespace
}  // namespace lrod::eval
