// Candidate generation speed on real 640x480 frames: the ten mOSD tabletop scenes (PCL data
// repository; cropped to the table) and ten frames of 7-Scenes' red kitchen (whole rooms:
// table, shelves, walls; every 11th of frames 280-379). The product target is ~470 input
// frames/s on 2 cores with about a quarter kept, so about 10 ms per kept frame on one core.
// Each benchmark cycles through its frames; the reported time is per frame.
//
//   build/dev/bench/candidates_bench [--benchmark_filter=Planes]

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <opencv2/imgcodecs.hpp>

#include "discovery/candidate_generator.h"
#include "discovery/constraints/shape3d.h"
#include "discovery/features.h"

namespace lrod::discovery {
namespace {

const std::string kData = std::string(LROD_SOURCE_DIR) + "/../shared/data/real/";

const char* const kScenes[] = {"test0",  "test8",  "test16", "test20", "test24",
                               "test31", "test38", "test50", "test55", "test64"};

const std::vector<Frame>& MosdFrames() {
  static const std::vector<Frame> frames = [] {
    std::vector<Frame> out;
    for (const char* scene : kScenes) {
      const std::string path = kData + "pcl_mosd/test/" + scene + ".pcd";
      pcl::PointCloud<pcl::PointXYZRGBA> cloud;
      if (pcl::io::loadPCDFile(path, cloud) < 0 || cloud.width != 640 || cloud.height != 480) {
        continue;
      }
      Frame frame;
      frame.index = out.size();
      frame.source = path;
      frame.depth = cv::Mat(480, 640, CV_32FC1);
      frame.color = cv::Mat(480, 640, CV_8UC3);
      for (int i = 0; i < 640 * 480; ++i) {
        const auto& p = cloud[i];
        frame.depth.at<float>(i / 640, i % 640) = std::isfinite(p.z) ? p.z : 0.0f;
        frame.color.at<cv::Vec3b>(i / 640, i % 640) = cv::Vec3b(p.b, p.g, p.r);
      }
      out.push_back(std::move(frame));
    }
    return out;
  }();
  return frames;
}

// 7-Scenes red kitchen: colour JPEG, depth PNG in millimetres, 4x4 camera-to-world pose.
const std::vector<Frame>& KitchenFrames() {
  static const std::vector<Frame> frames = [] {
    std::vector<Frame> out;
    for (int index = 280; index < 380; index += 11) {
      char name[32];
      std::snprintf(name, sizeof name, "frame-%06d", index);
      const std::string base = kData + "7scenes_redkitchen/frames/" + name;
      Frame frame;
      frame.index = static_cast<uint64_t>(index);
      frame.source = base;
      frame.color = cv::imread(base + ".color.jpg", cv::IMREAD_COLOR);
      const cv::Mat millimetres = cv::imread(base + ".depth.png", cv::IMREAD_UNCHANGED);
      if (frame.color.empty() || millimetres.empty()) continue;
      millimetres.convertTo(frame.depth, CV_32FC1, 1.0 / 1000.0);
      std::ifstream pose_file(base + ".pose.txt");
      Eigen::Matrix4d pose;
      for (int i = 0; i < 16; ++i) pose_file >> pose(i / 4, i % 4);
      if (pose_file) frame.pose = Eigen::Isometry3d(pose);
      out.push_back(std::move(frame));
    }
    return out;
  }();
  return frames;
}

CameraIntrinsics KitchenIntrinsics() {
  CameraIntrinsics k;  // camera-intrinsics.txt: 585, 585, 320, 240
  k.fx = k.fy = 585.0;
  k.cx = 320.0;
  k.cy = 240.0;
  return k;
}

void RunGenerator(benchmark::State& state, const std::string& name, const nlohmann::json& options,
                  const std::vector<Frame>& frames, const CameraIntrinsics& intrinsics) {
  if (frames.empty()) {
    state.SkipWithError("frames not found under ../shared/data/real");
    return;
  }
  auto generator = CandidateGeneratorRegistry::Builtin().Create(name, options);
  if (!generator.ok()) {
    state.SkipWithError(std::string(generator.status().message()).c_str());
    return;
  }
  size_t next = 0;
  size_t candidates = 0;
  for (auto _ : state) {
    auto result = (*generator)->Generate(frames[next], intrinsics, {next, 0, true});
    if (!result.ok()) {
      state.SkipWithError(std::string(result.status().message()).c_str());
      return;
    }
    candidates += result->size();
    benchmark::DoNotOptimize(result->data());
    next = (next + 1) % frames.size();
  }
  state.counters["candidates/frame"] =
      benchmark::Counter(static_cast<double>(candidates) / state.iterations());
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                  benchmark::Counter::kIsRate);
}

nlohmann::json StepOptions(const benchmark::State& state) {
  return {{"segmentation", {{"step", state.range(0)}}}};
}

void BM_Planes(benchmark::State& state) {
  RunGenerator(state, "planes", StepOptions(state), MosdFrames(), CameraIntrinsics{});
}
BENCHMARK(BM_Planes)->Arg(4)->Arg(2)->ArgName("step")->Unit(benchmark::kMillisecond);

void BM_DepthSegments(benchmark::State& state) {
  RunGenerator(state, "depth_segments", StepOptions(state), MosdFrames(), CameraIntrinsics{});
}
BENCHMARK(BM_DepthSegments)->Arg(4)->Arg(2)->ArgName("step")->Unit(benchmark::kMillisecond);

void BM_PlanesKitchen(benchmark::State& state) {
  RunGenerator(state, "planes", StepOptions(state), KitchenFrames(), KitchenIntrinsics());
}
BENCHMARK(BM_PlanesKitchen)->Arg(4)->Arg(2)->ArgName("step")->Unit(benchmark::kMillisecond);

void BM_DepthSegmentsKitchen(benchmark::State& state) {
  RunGenerator(state, "depth_segments", StepOptions(state), KitchenFrames(), KitchenIntrinsics());
}
BENCHMARK(BM_DepthSegmentsKitchen)->Arg(4)->ArgName("step")->Unit(benchmark::kMillisecond);

// Θ3D on real candidates: every pair of the 7-Scenes kitchen frames' candidates (1 cm FPFH, the
// local step's descriptors, at most 128 a side). The reported time is per pair.
void BM_Shape3dKitchenPairs(benchmark::State& state) {
  static const std::vector<Candidate> candidates = [] {
    std::vector<Candidate> out;
    auto generator = CandidateGeneratorRegistry::Builtin().Create("planes", nlohmann::json::object());
    if (!generator.ok()) return out;
    const std::vector<Frame>& frames = KitchenFrames();
    for (size_t i = 0; i < frames.size(); ++i) {
      auto result = (*generator)->Generate(frames[i], KitchenIntrinsics(), {i, 0, true});
      if (!result.ok()) continue;
      for (Candidate& c : *result) {
        ComputeFeatures(c, FeatureOptions::Local());
        out.push_back(std::move(c));
      }
    }
    return out;
  }();
  if (candidates.size() < 2) {
    state.SkipWithError("no candidates: frames not found under ../shared/data/real");
    return;
  }
  auto shape3d = Shape3dConstraint::Create({});
  size_t i = 0, j = 1;
  double sum = 0.0;
  for (auto _ : state) {
    sum += (*shape3d)->EdgeProbability(candidates[i], candidates[j]);
    if (++j == candidates.size()) j = ++i + 1;
    if (j >= candidates.size()) i = 0, j = 1;
  }
  benchmark::DoNotOptimize(sum);
  state.counters["candidates"] = benchmark::Counter(static_cast<double>(candidates.size()));
}
BENCHMARK(BM_Shape3dKitchenPairs)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace lrod::discovery

BENCHMARK_MAIN();
