// The object models' statistical outlier removal (ModelMerger::Finish): PCL's filter (a k-d tree
// query per point) against StatisticalInliers (rings of grid cells), on a model like the global
// step's: a 20 x 15 x 10 cm box's surface seen in eight views, each a little off the others and
// noisy, merged on the 3 mm voxel grid. The argument of BM_StatisticalInliers is the cell size in
// tenths of a voxel. Both keep the same points (discovery/outlier_filter_test.cc).
//
//   build/dev/bench/outlier_bench

#include <cmath>
#include <map>
#include <random>
#include <tuple>
#include <vector>

#include <benchmark/benchmark.h>

#include "discovery/outlier_filter.h"
#include "discovery/testing/pcl_outlier_reference.h"

namespace lrod::discovery {
namespace {

constexpr float kVoxel = 0.003f;  // ModelOptions::voxel_size
constexpr int kNeighbours = 12;   // ModelOptions::outlier_neighbours
constexpr double kStddev = 2.0;   // ModelOptions::outlier_stddev

const std::vector<Eigen::Vector3f>& MergedModel() {
  static const std::vector<Eigen::Vector3f> model = [] {
    std::mt19937 random(1);
    std::normal_distribution<float> noise(0.0f, 0.001f), shift(0.0f, 0.0015f);
    const Eigen::Vector3f half(0.1f, 0.075f, 0.05f);
    // Voxel centroids: sums and counts per cell.
    std::map<std::tuple<int, int, int>, std::pair<Eigen::Vector3f, int>> cells;
    for (int view = 0; view < 8; ++view) {
      const Eigen::Vector3f offset(shift(random), shift(random), shift(random));
      for (int axis = 0; axis < 3; ++axis) {
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        for (const float side : {-1.0f, 1.0f}) {
          for (float a = -half[u]; a <= half[u]; a += 0.0015f) {
            for (float b = -half[v]; b <= half[v]; b += 0.0015f) {
              Eigen::Vector3f p;
              p[axis] = side * half[axis];
              p[u] = a;
              p[v] = b;
              p += offset + Eigen::Vector3f(noise(random), noise(random), noise(random));
              p += Eigen::Vector3f(2.4f, -1.3f, 0.9f);  // somewhere in a room
              const auto key = std::make_tuple(static_cast<int>(std::floor(p.x() / kVoxel)),
                                               static_cast<int>(std::floor(p.y() / kVoxel)),
                                               static_cast<int>(std::floor(p.z() / kVoxel)));
              auto& [sum, count] = cells[key];
              if (count == 0) sum.setZero();
              sum += p;
              ++count;
            }
          }
        }
      }
    }
    std::vector<Eigen::Vector3f> points;
    for (const auto& [key, cell] : cells) points.push_back(cell.first / static_cast<float>(cell.second));
    return points;
  }();
  return model;
}

void BM_PclOutlierRemoval(benchmark::State& state) {
  const std::vector<Eigen::Vector3f>& model = MergedModel();
  for (auto _ : state) {
    std::vector<uint32_t> kept = testing::PclStatisticalInliers(model, kNeighbours, kStddev);
    benchmark::DoNotOptimize(kept.data());
  }
  state.counters["points"] = static_cast<double>(model.size());
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(model.size()));
}
BENCHMARK(BM_PclOutlierRemoval)->Unit(benchmark::kMillisecond);

void BM_StatisticalInliers(benchmark::State& state) {
  const std::vector<Eigen::Vector3f>& model = MergedModel();
  const float cell = kVoxel * static_cast<float>(state.range(0)) / 10.0f;
  for (auto _ : state) {
    std::vector<uint32_t> kept = StatisticalInliers(model, kNeighbours, kStddev, cell);
    benchmark::DoNotOptimize(kept.data());
  }
  state.counters["points"] = static_cast<double>(model.size());
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(model.size()));
}
BENCHMARK(BM_StatisticalInliers)->Arg(7)->Arg(10)->Arg(15)->Arg(20)->Arg(30)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace lrod::discovery

BENCHMARK_MAIN();
