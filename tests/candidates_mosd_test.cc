// Candidate generation on the real, labelled mOSD tabletop scenes (PCL data repository,
// ../shared/data/real/pcl_mosd). Each organized 640x480 cloud becomes a Frame (depth = z,
// colour from rgba); candidates are scored against the per-point labels (0 NaN, 1-9 table,
// label / 10 = object for labels >= 20) with the paper's candidate purity (§VII-B):
//   purity    share of candidates with > 80% of their pixels on one ground-truth object
//   coverage  share of ground-truth objects with a pure candidate covering > 50% of them
// Each test prints its row of the table. To measure other options, set LROD_CANDIDATE_OPTIONS
// to a JSON patch of the generator's options; LROD_CANDIDATE_DUMP=DIR writes each scene's
// candidates as DIR/<generator>_<scene>.png.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <opencv2/imgcodecs.hpp>

#include "discovery/candidate_generator.h"

namespace lrod::discovery {
namespace {

const std::string kSceneDir = LROD_SOURCE_DIR "/../shared/data/real/pcl_mosd/test/";

CameraIntrinsics MosdIntrinsics() {
  CameraIntrinsics k;  // fitted to the stored xyz: 525, 525, 319.5, 239.5
  k.fx = k.fy = 525.0;
  k.cx = 319.5;
  k.cy = 239.5;
  k.width = 640;
  k.height = 480;
  return k;
}

struct Scene {
  Frame frame;
  std::vector<uint16_t> object;  // per pixel: 0 none/NaN, 1 table, >= 2 object id (label / 10)
};

Scene LoadScene(const std::string& name) {
  Scene scene;
  pcl::PointCloud<pcl::PointXYZRGBL> cloud;
  const std::string path = kSceneDir + name + ".pcd";
  if (pcl::io::loadPCDFile(path, cloud) < 0) {
    ADD_FAILURE() << "cannot read " << path;
    return scene;
  }
  EXPECT_EQ(cloud.width, 640u);
  EXPECT_EQ(cloud.height, 480u);
  scene.frame.index = 0;
  scene.frame.source = path;
  scene.frame.depth = cv::Mat(480, 640, CV_32FC1, cv::Scalar(0));
  scene.frame.color = cv::Mat(480, 640, CV_8UC3);
  scene.object.assign(640 * 480, 0);
  for (int i = 0; i < 640 * 480; ++i) {
    const pcl::PointXYZRGBL& p = cloud[i];
    const int y = i / 640;
    const int x = i % 640;
    scene.frame.depth.at<float>(y, x) = std::isfinite(p.z) ? p.z : 0.0f;
    scene.frame.color.at<cv::Vec3b>(y, x) = cv::Vec3b(p.b, p.g, p.r);
    if (std::isfinite(p.z)) {
      scene.object[i] = p.label >= 20 ? p.label / 10 : (p.label >= 1 ? 1 : 0);
    }
  }
  return scene;
}

struct Score {
  int candidates = 0;
  int pure = 0;
  int objects = 0;
  int covered = 0;
  double objectness_pure = 0.0;    // mean over pure candidates
  double objectness_impure = 0.0;  // mean over the others
  double ms = 0.0;
  double purity() const { return candidates == 0 ? 0.0 : static_cast<double>(pure) / candidates; }
  double coverage() const { return objects == 0 ? 0.0 : static_cast<double>(covered) / objects; }
};

Score Evaluate(const Scene& scene, const std::vector<Candidate>& candidates) {
  Score score;
  std::map<uint16_t, int> object_pixels;
  for (uint16_t o : scene.object) {
    if (o >= 2) ++object_pixels[o];
  }
  score.objects = static_cast<int>(object_pixels.size());
  std::map<uint16_t, double> best_cover;
  for (const Candidate& c : candidates) {
    std::map<uint16_t, int> hits;
    for (uint32_t px : c.pixels) ++hits[scene.object[px]];
    uint16_t best = 0;
    int best_hits = 0;
    for (const auto& [o, h] : hits) {
      if (o >= 2 && h > best_hits) {
        best = o;
        best_hits = h;
      }
    }
    ++score.candidates;
    if (best_hits > 0.8 * static_cast<double>(c.pixels.size())) {
      ++score.pure;
      score.objectness_pure += c.objectness;
      best_cover[best] = std::max(best_cover[best],
                                  static_cast<double>(best_hits) / object_pixels[best]);
    } else {
      score.objectness_impure += c.objectness;
    }
  }
  if (score.pure > 0) score.objectness_pure /= score.pure;
  if (score.candidates > score.pure) score.objectness_impure /= score.candidates - score.pure;
  for (const auto& [o, cover] : best_cover) score.covered += cover > 0.5;
  return score;
}

struct SceneCase {
  const char* name;
  // Asserted minima, a little below what was measured (see the table in the commit message).
  double min_purity;
  double min_coverage;
};
void PrintTo(const SceneCase& c, std::ostream* os) { *os << c.name; }

// Runs generator `name` with its default options (or LROD_CANDIDATE_OPTIONS) on one scene and
// prints a table row:
// generator | scene | candidates | pure | purity | objects | covered | coverage |
// mean objectness of pure / impure candidates | ms
Score RunScene(const std::string& generator_name, const SceneCase& param,
               std::vector<Candidate>* out = nullptr) {
  const Scene scene = LoadScene(param.name);
  if (scene.frame.depth.empty()) return {};
  nlohmann::json options = nullptr;
  if (const char* patch = std::getenv("LROD_CANDIDATE_OPTIONS")) {
    options = nlohmann::json::parse(patch, nullptr, /*allow_exceptions=*/false);
    EXPECT_FALSE(options.is_discarded()) << "LROD_CANDIDATE_OPTIONS is not JSON: " << patch;
  }
  auto generator = CandidateGeneratorRegistry::Builtin().Create(generator_name, options);
  EXPECT_TRUE(generator.ok()) << generator.status();
  if (!generator.ok()) return {};
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<std::vector<Candidate>> candidates =
      (*generator)->Generate(scene.frame, MosdIntrinsics(), {7, 1, true});
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  EXPECT_TRUE(candidates.ok()) << candidates.status();
  if (!candidates.ok()) return {};
  if (const char* dir = std::getenv("LROD_CANDIDATE_DUMP")) {
    cv::Mat image = scene.frame.color * 0.35;
    for (size_t k = 0; k < candidates->size(); ++k) {
      const cv::Vec3b colour((k * 67 + 50) % 255, (k * 131 + 90) % 255, (k * 29 + 170) % 255);
      for (uint32_t px : (*candidates)[k].pixels) image.at<cv::Vec3b>(px / 640, px % 640) = colour;
    }
    cv::imwrite(std::string(dir) + "/" + generator_name + "_" + param.name + ".png", image);
  }
  Score score = Evaluate(scene, *candidates);
  score.ms = ms;
  std::printf("| %-14s | %-6s | %3d | %3d | %5.1f%% | %3d | %3d | %5.1f%% | %.2f / %.2f | %6.1f |\n",
              generator_name.c_str(), param.name, score.candidates, score.pure,
              100.0 * score.purity(), score.objects, score.covered, 100.0 * score.coverage(),
              score.objectness_pure, score.objectness_impure, score.ms);
  if (out != nullptr) *out = std::move(*candidates);
  return score;
}

class PlanesOnMosd : public ::testing::TestWithParam<SceneCase> {};

TEST_P(PlanesOnMosd, FindsTheTableAndPureCandidatesOfTheObjects) {
  std::vector<Candidate> candidates;
  const Score score = RunScene("planes", GetParam(), &candidates);
  ASSERT_FALSE(candidates.empty());
  // The table is the only large plane of these cropped scenes: horizontal, seen from above
  // (the camera looks down at it by 35-45°: normal towards the camera, d = camera height).
  const std::vector<SupportPlane>& planes = candidates.front().support_planes;
  ASSERT_EQ(planes.size(), 1u);
  EXPECT_FALSE(planes[0].vertical);
  EXPECT_LT(planes[0].normal.y(), -0.7f);
  EXPECT_NEAR(planes[0].d, 0.59f, 0.02f);  // fitted by PCA on the labelled table: 0.587-0.593
  for (const Candidate& c : candidates) {
    EXPECT_EQ(c.frame_id, 7u);
    EXPECT_EQ(c.id >> 12, 7u);
    EXPECT_GE(c.objectness, 0.0f);
    EXPECT_LE(c.objectness, 1.0f);
  }
  EXPECT_GE(score.purity(), GetParam().min_purity);
  EXPECT_GE(score.coverage(), GetParam().min_coverage);
}

// Measured (default options, step 4): purity 100% on every scene; coverage 100% on the box,
// cylinder and mixed scenes and on test55, 13/15 on test64 (session 13: gentle concave curves
// are no creases; before, 13/14 and 12/15).
INSTANTIATE_TEST_SUITE_P(
    Real, PlanesOnMosd,
    ::testing::Values(SceneCase{"test0", 0.95, 0.95}, SceneCase{"test8", 0.95, 0.95},
                      SceneCase{"test16", 0.95, 0.95}, SceneCase{"test20", 0.95, 0.95},
                      SceneCase{"test24", 0.95, 0.95}, SceneCase{"test31", 0.95, 0.95},
                      SceneCase{"test38", 0.95, 0.95}, SceneCase{"test50", 0.95, 0.95},
                      SceneCase{"test55", 0.95, 0.95}, SceneCase{"test64", 0.95, 0.85}),
    [](const ::testing::TestParamInfo<SceneCase>& info) { return std::string(info.param.name); });

class DepthSegmentsOnMosd : public ::testing::TestWithParam<SceneCase> {};

TEST_P(DepthSegmentsOnMosd, FindsPureCandidatesWithoutAPlaneModel) {
  std::vector<Candidate> candidates;
  const Score score = RunScene("depth_segments", GetParam(), &candidates);
  for (const Candidate& c : candidates) EXPECT_TRUE(c.support_planes.empty());
  EXPECT_GE(score.purity(), GetParam().min_purity);
  EXPECT_GE(score.coverage(), GetParam().min_coverage);
}

// Measured (default options, step 4): purity 100% on the box and cylinder scenes, 8/9 on
// test50, 17/23 on test55 (the rest are pieces of the table), 21/22 on test64; coverage 100%
// but 11/15 on test64 (session 13; before, 20/26 and 22/23 pure, 13/14 and 10/15 covered).
INSTANTIATE_TEST_SUITE_P(
    Real, DepthSegmentsOnMosd,
    ::testing::Values(SceneCase{"test0", 0.95, 0.95}, SceneCase{"test8", 0.95, 0.95},
                      SceneCase{"test16", 0.95, 0.95}, SceneCase{"test20", 0.95, 0.95},
                      SceneCase{"test24", 0.95, 0.95}, SceneCase{"test31", 0.95, 0.95},
                      SceneCase{"test38", 0.95, 0.95}, SceneCase{"test50", 0.85, 0.95},
                      SceneCase{"test55", 0.7, 0.95}, SceneCase{"test64", 0.9, 0.7}),
    [](const ::testing::TestParamInfo<SceneCase>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace lrod::discovery
