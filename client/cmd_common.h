#pragma once
// Flags and helpers that several `lrod` commands share (client/cmd_*.cc).

#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "client/coordinator_client.h"
#include "pipeline/pipeline.h"

namespace lrod::cli {

// --coordinator ADDR and --timeout S.
struct CoordinatorFlags {
  std::string address;
  double timeout_s = 5.0;

  // Adds the flags to `sub`; `required` makes --coordinator mandatory.
  void Add(CLI::App* sub, bool required);
  absl::StatusOr<client::CoordinatorConnection> Connect() const;
};

// A pipeline configuration file (`lrod run --config`): its JSON as written and the options it
// gives over the defaults. An empty path gives {} and the defaults. Errors name the file.
struct PipelineConfig {
  nlohmann::json json = nlohmann::json::object();
  pipeline::PipelineOptions options;
};
absl::StatusOr<PipelineConfig> LoadPipelineConfig(const std::string& path);

// "1.2 KiB", "3.4 MiB".
std::string HumanBytes(uint64_t bytes);

}  // namespace lrod::cli
