#include "client/cmd_common.h"

#include <fstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace lrod::cli {

void CoordinatorFlags::Add(CLI::App* sub, bool required) {
  CLI::Option* opt = sub->add_option(
      "--coordinator", address, "Address of the lrod-coordinator, host:port (e.g. localhost:7070)");
  if (required) opt->required();
  sub->add_option("--timeout", timeout_s,
                  "Seconds to wait for the coordinator to answer before giving up (default 5)");
}

absl::StatusOr<client::CoordinatorConnection> CoordinatorFlags::Connect() const {
  client::ConnectOptions options;
  options.connect_timeout_s = timeout_s;
  if (auto s = options.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--timeout must be a number of seconds > 0, got ", timeout_s));
  }
  return client::ConnectCoordinator(address, options);
}

absl::StatusOr<PipelineConfig> LoadPipelineConfig(const std::string& path) {
  PipelineConfig config;
  if (!path.empty()) {
    std::ifstream in(path);
    if (!in) return absl::NotFoundError(absl::StrCat("cannot open config file ", path));
    try {
      config.json = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": ", e.what()));
    }
    if (!config.json.is_object()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": a configuration is a JSON object"));
    }
  }
  absl::StatusOr<pipeline::PipelineOptions> options = pipeline::OptionsFromJson(config.json);
  if (!options.ok()) {
    if (path.empty()) return options.status();
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", options.status().message()));
  }
  config.options = *std::move(options);
  return config;
}

std::string HumanBytes(uint64_t bytes) {
  if (bytes < 1024) return absl::StrCat(bytes, " B");
  if (bytes < (1u << 20)) return absl::StrFormat("%.1f KiB", bytes / 1024.0);
  return absl::StrFormat("%.1f MiB", bytes / (1024.0 * 1024.0));
}

}  // namespace lrod::cli
