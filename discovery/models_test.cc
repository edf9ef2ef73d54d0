#include "discovery/models.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace lrod::discovery {
namespace {

// Points on the five visible faces of an axis-aligned box (no bottom), about `step` apart,
// jittered like a real scan (a regular grid makes ICP slide by whole grid steps).
std::vector<Eigen::Vector3f> BoxSurface(const Eigen::Vector3f& centre, const Eigen::Vector3f& size,
                                        float step, uint32_t seed = 1) {
  std::vector<Eigen::Vector3f> out;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(-step / 2, step / 2);
  const Eigen::Vector3f lo = centre - size / 2, hi = centre + size / 2;
  for (float x = lo.x(); x <= hi.x() + 1e-6f; x += step) {
    for (float y = lo.y(); y <= hi.y() + 1e-6f; y += step) {
      out.emplace_back(x + jitter(rng), y + jitter(rng), hi.z());
    }
  }
  for (float z = lo.z(); z <= hi.z() + 1e-6f; z += step) {
    for (float x = lo.x(); x <= hi.x() + 1e-6f; x += step) {
      out.emplace_back(x + jitter(rng), lo.y(), z + jitter(rng));
      out.emplace_back(x + jitter(rng), hi.y(), z + jitter(rng));
    }
    for (float y = lo.y(); y <= hi.y() + 1e-6f; y += step) {
      out.emplace_back(lo.x(), y + jitter(rng), z + jitter(rng));
      out.emplace_back(hi.x(), y + jitter(rng), z + jitter(rng));
    }
  }
  return out;
}

Candidate MakeCandidate(std::vector<Eigen::Vector3f> points, std::array<uint8_t, 3> color) {
  Candidate c;
  c.points_world = std::move(points);
  c.colors.assign(c.points_world.size(), color);
  return c;
}

Eigen::Vector3f Mean(const std::vector<Eigen::Vector3f>& p) {
  Eigen::Vector3f s = Eigen::Vector3f::Zero();
  for (const auto& q : p) s += q;
  return s / static_cast<float>(p.size());
}

TEST(MergeCandidates, VoxelGridBoundsTheDensityAndAveragesColour) {
  const auto surface = BoxSurface({0, 0, 1}, {0.1f, 0.06f, 0.08f}, 0.001f);
  Candidate a = MakeCandidate(surface, {200, 0, 0});
  Candidate b = MakeCandidate(surface, {100, 0, 0});
  const Candidate* members[] = {&a, &b};
  ModelOptions options;
  options.icp_refine = false;
  const PointModel m = MergeCandidates(members, options);
  // 1 mm samples on a 3 mm grid: roughly a ninth of the points of one copy survive.
  EXPECT_LT(m.size(), surface.size() / 5);
  EXPECT_GT(m.size(), surface.size() / 15);
  for (const auto& c : m.colors) EXPECT_NEAR(c[0], 150, 1);
}

TEST(MergeCandidates, KeepsOnlyCellsThatEnoughMembersOccupy) {
  // Four views of a box; one also holds a patch of the wall 10 cm behind it (an impure
  // candidate). With min_cell_support 3 the patch stays out; with 0, or with only three
  // members (no more than the support asked for), it stays in.
  const auto surface = BoxSurface({0, 0, 1}, {0.1f, 0.06f, 0.08f}, 0.003f);
  std::vector<Eigen::Vector3f> polluted = surface;
  for (float x = -0.05f; x <= 0.05f; x += 0.003f) {
    for (float z = 0.96f; z <= 1.04f; z += 0.003f) polluted.emplace_back(x, 0.13f, z);
  }
  std::vector<Candidate> views;
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    views.push_back(MakeCandidate(BoxSurface({0, 0, 1}, {0.1f, 0.06f, 0.08f}, 0.003f, seed), {90, 90, 90}));
  }
  views.push_back(MakeCandidate(polluted, {90, 90, 90}));
  const auto behind = [](const PointModel& m) {
    return std::count_if(m.points.begin(), m.points.end(), [](const auto& p) { return p.y() > 0.1f; });
  };
  ModelOptions options;
  options.icp_refine = false;
  options.min_cell_support = 3;
  const Candidate* four[] = {&views[0], &views[1], &views[2], &views[3]};
  const PointModel filtered = MergeCandidates(four, options);
  EXPECT_EQ(behind(filtered), 0);
  EXPECT_GT(filtered.size(), 1000u);  // the box is kept
  options.min_cell_support = 0;
  EXPECT_GT(behind(MergeCandidates(four, options)), 500);
  options.min_cell_support = 3;
  const Candidate* three[] = {&views[0], &views[1], &views[3]};
  EXPECT_GT(behind(MergeCandidates(three, options)), 500);
}

TEST(MergeCandidates, IcpCorrectsASmallOdometryError) {
  // The box is off the 3 mm grid: a face on a cell boundary would split between two cells by
  // rounding alone (z = 1.05 is one).
  const Eigen::Vector3f centre(0.0007f, 0.0011f, 1.0013f);
  const auto surface = BoxSurface(centre, {0.12f, 0.08f, 0.1f}, 0.002f);
  std::vector<Eigen::Vector3f> shifted;
  const Eigen::Vector3f error(0.008f, -0.005f, 0.004f);
  for (const auto& p : BoxSurface(centre, {0.12f, 0.08f, 0.1f}, 0.002f, 2)) {
    shifted.push_back(p + error);
  }
  Candidate reference = MakeCandidate(surface, {10, 20, 30});
  reference.points_world.push_back(centre + Eigen::Vector3f(0, 0, 0.05f));  // one more point: the reference
  reference.colors.push_back({10, 20, 30});
  Candidate drifted = MakeCandidate(shifted, {10, 20, 30});
  const Candidate* members[] = {&drifted, &reference};

  ModelOptions with_icp;
  ModelOptions without_icp;
  without_icp.icp_refine = false;
  const PointModel refined = MergeCandidates(members, with_icp);
  const PointModel raw = MergeCandidates(members, without_icp);
  // Without ICP the two copies stay apart and occupy about twice the voxels.
  EXPECT_LT(static_cast<double>(refined.size()), 0.7 * static_cast<double>(raw.size()));
  // The merge lies on the reference's surface: its points are within a voxel's rounding of the
  // reference's model, while the unrefined copy lies the odometry error (along each face's
  // normal: 4-8 mm) away.
  const Candidate* alone[] = {&reference};
  const PointModel reference_model = MergeCandidates(alone, with_icp);
  auto mean_distance_to_reference = [&](const PointModel& m) {
    double total = 0.0;
    for (const auto& p : m.points) {
      float nearest = std::numeric_limits<float>::infinity();
      for (const auto& q : reference_model.points) nearest = std::min(nearest, (p - q).squaredNorm());
      total += std::sqrt(nearest);
    }
    return total / static_cast<double>(m.size());
  };
  // (Measured: 0.55 mm and 2.9 mm; the raw merge's half from the reference itself is at 0.)
  EXPECT_LT(mean_distance_to_reference(refined), 0.001);
  EXPECT_GT(mean_distance_to_reference(raw), 0.002);
}

TEST(MergeCandidates, ImplausibleCorrectionKeepsOdometry) {
  const auto surface = BoxSurface({0, 0, 1}, {0.1f, 0.1f, 0.1f}, 0.002f);
  std::vector<Eigen::Vector3f> far;
  for (const auto& p : surface) far.push_back(p + Eigen::Vector3f(0.5f, 0, 0));
  Candidate a = MakeCandidate(surface, {1, 2, 3});
  a.points_world.push_back({0, 0, 0.9f});
  a.colors.push_back({1, 2, 3});
  Candidate b = MakeCandidate(far, {1, 2, 3});
  const Candidate* members[] = {&a, &b};
  const PointModel m = MergeCandidates(members, ModelOptions{});
  // Two separate boxes: the far one was not pulled over.
  float max_x = -1;
  for (const auto& p : m.points) max_x = std::max(max_x, p.x());
  EXPECT_GT(max_x, 0.5f);
}

TEST(SilencePclConsole, IcpThatPairsTooFewPointsPrintsNothing) {
  // Half a metre apart: ICP pairs no points within 2 cm, and PCL reports it as an error.
  const auto surface = BoxSurface({0, 0, 1}, {0.1f, 0.1f, 0.1f}, 0.004f);
  std::vector<Eigen::Vector3f> far;
  for (const auto& p : surface) far.push_back(p + Eigen::Vector3f(0.5f, 0, 0));
  const Candidate a = MakeCandidate(surface, {1, 2, 3});
  const Candidate b = MakeCandidate(far, {1, 2, 3});
  const Candidate* members[] = {&a, &b};
  ::testing::internal::CaptureStderr();
  MergeCandidates(members, ModelOptions{});
  const std::string loud = ::testing::internal::GetCapturedStderr();
  ASSERT_NE(loud.find("correspondences"), std::string::npos) << loud;  // the premise
  SilencePclConsole();
  ::testing::internal::CaptureStderr();
  MergeCandidates(members, ModelOptions{});
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST(MergeModels, AlignsPartialModelsOfDifferentVisits) {
  const auto surface = BoxSurface({1, 2, 0.8f}, {0.15f, 0.1f, 0.2f}, 0.003f);
  PointModel first;
  first.points = surface;
  first.colors.assign(surface.size(), {50, 60, 70});
  PointModel second;  // the same object, put down 40 cm away on a later visit
  for (const auto& p : surface) second.points.push_back(p + Eigen::Vector3f(0.4f, -0.1f, 0));
  second.colors.assign(surface.size(), {50, 60, 70});
  second.points.pop_back();
  second.colors.pop_back();
  const PointModel* parts[] = {&first, &second};
  const PointModel merged = MergeModels(parts, ModelOptions{});
  const PointModel* only_first[] = {&first};
  const PointModel first_model = MergeModels(only_first, ModelOptions{});
  EXPECT_LT((Mean(merged.points) - Mean(first_model.points)).norm(), 0.004f);  // about a voxel
  EXPECT_LT(merged.size(), surface.size() + surface.size() / 5);
}

TEST(MergeModels, OutlierRemovalDropsStrayPoints) {
  const auto surface = BoxSurface({0, 0, 1}, {0.1f, 0.1f, 0.1f}, 0.003f);
  PointModel part;
  part.points = surface;
  part.points.push_back({0.5f, 0.5f, 1.5f});
  part.colors.assign(part.points.size(), {0, 0, 0});
  const PointModel* parts[] = {&part};
  const PointModel cleaned = MergeModels(parts, ModelOptions{});
  for (const auto& p : cleaned.points) EXPECT_LT(p.x(), 0.2f);
}

TEST(ModelMerger, OnePartAtATimeGivesMergeModelsFloats) {
  // Three visits of one box, moved and turned a little; the second has the most points.
  const auto surface = BoxSurface({1, 2, 0.8f}, {0.15f, 0.1f, 0.2f}, 0.003f);
  std::vector<PointModel> visits(3);
  for (int v = 0; v < 3; ++v) {
    const Eigen::Isometry3f moved = Eigen::Translation3f(0.05f * v, -0.03f * v, 0.0f) *
                                    Eigen::AngleAxisf(0.04f * v, Eigen::Vector3f::UnitZ());
    for (size_t i = 0; i < surface.size(); ++i) {
      if (v != 1 && i % 7 == 0) continue;
      visits[v].points.push_back(moved * surface[i]);
      visits[v].colors.push_back({static_cast<uint8_t>(40 + 30 * v), static_cast<uint8_t>(i % 200), 90});
    }
  }
  const PointModel* parts[] = {&visits[0], &visits[1], &visits[2]};
  const PointModel whole = MergeModels(parts, ModelOptions{});

  ModelMerger merger(visits[1], ModelOptions{});
  merger.Add(visits[0]);
  merger.AddReference();
  merger.Add(visits[2]);
  const PointModel streamed = merger.Finish();
  EXPECT_EQ(streamed.points, whole.points);
  EXPECT_EQ(streamed.colors, whole.colors);

  // Another reference gives other floats: the comparison above can fail.
  ModelMerger other(visits[0], ModelOptions{});
  other.AddReference();
  other.Add(visits[1]);
  other.Add(visits[2]);
  EXPECT_NE(other.Finish().points, whole.points);
}

TEST(ModelOptions, ValidateNamesTheFieldAndJsonRoundTrips) {
  ModelOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.voxel_size = 0;
  EXPECT_EQ(o.Validate().message(), "models.voxel_size must be > 0, got 0");
  o = ModelOptions{};
  o.min_cell_support = -1;
  EXPECT_EQ(o.Validate().message(), "models.min_cell_support must be >= 0");
  ModelOptions p;
  p.icp_max_points = 777;
  p.icp_refine = false;
  p.min_cell_support = 5;
  const ModelOptions back = nlohmann::json(p).get<ModelOptions>();
  EXPECT_EQ(back.icp_max_points, 777);
  EXPECT_EQ(back.min_cell_support, 5);
  EXPECT_FALSE(back.icp_refine);
}

TEST(ModelAsCandidate, CarriesPointsAndColours) {
  PointModel m;
  m.points = {{1, 2, 3}, {4, 5, 6}};
  m.colors = {{1, 1, 1}, {2, 2, 2}};
  const Candidate c = ModelAsCandidate(m, 42);
  EXPECT_EQ(c.id, 42u);
  EXPECT_EQ(c.points_world.size(), 2u);
  EXPECT_EQ(c.colors[1][0], 2);
}

}  // namespace
}  // namespace lrod::discovery
