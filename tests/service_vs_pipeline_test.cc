// The service adds nothing to the algorithm: `lrod run` (frames compressed into the store,
// sequences leased to a worker over gRPC, partial models carried back as protobuf) finds the
// same objects, to the millimetre, as the pipeline run in memory on the same stream.

#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "dataset/open_dataset.h"
#include "pipeline/pipeline.h"
#include "tests/support/run_command.h"

namespace lrod {
namespace {

namespace fs = std::filesystem;

constexpr char kDataset[] = "sim:kitchen?minutes=0.4&seed=3";

TEST(ServiceVsPipeline, LrodRunFindsTheObjectsOfTheInMemoryPipeline) {
  pipeline::PipelineOptions options;
  options.threads = 2;
  auto dataset = OpenDataset(kDataset, options.dataset);
  ASSERT_TRUE(dataset.ok()) << dataset.status();
  auto in_memory = pipeline::RunPipeline(**dataset, options);
  ASSERT_TRUE(in_memory.ok()) << in_memory.status();
  ASSERT_GT(in_memory->objects.size(), 0u);

  const fs::path dir = fs::temp_directory_path() / ("lrod_service_vs_pipeline_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto run = testing::RunCommand(testing::LrodBinary() + " run '" + kDataset + "' --json --data-dir " + dir.string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto summary = nlohmann::json::parse(run.out);
  EXPECT_EQ(summary["frames_read"], in_memory->frames_read);
  EXPECT_EQ(summary["frames_kept"], in_memory->frames_kept);
  EXPECT_EQ(summary["sequences"], in_memory->sequences);
  EXPECT_EQ(summary["candidates"], in_memory->candidates);
  EXPECT_EQ(summary["partial_models"], in_memory->partial_models);
  nlohmann::json evaluations = nlohmann::json::object();
  for (const auto& [name, n] : in_memory->local_counters.EvaluationsByName()) evaluations[name] = n;
  EXPECT_EQ(summary["evaluations"], evaluations);

  const auto listed = testing::RunCommand(testing::LrodBinary() + " objects list --json --data-dir " + dir.string());
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  const auto objects = nlohmann::json::parse(listed.out)["objects"];
  ASSERT_EQ(objects.size(), in_memory->objects.size());
  for (size_t i = 0; i < objects.size(); ++i) {
    const discovery::ObjectModel& expected = in_memory->objects[i];
    EXPECT_EQ(objects[i]["candidates"], expected.candidate_ids.size()) << i;
    EXPECT_EQ(objects[i]["partial_models"], expected.partial_model_ids.size()) << i;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(objects[i]["centroid"][k].get<double>(), expected.centroid[k], 5e-4) << i;
      EXPECT_NEAR(objects[i]["size"][k].get<double>(), expected.size[k], 5e-4) << i;
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lrod
