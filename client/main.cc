// `lrod`: the command-line client and the embedded single-machine service (DESIGN.md §9).

#include <cstdio>
#include <optional>

#include <spdlog/sinks/stdout_color_sinks.h>  // also declares stderr_color_mt
#include <spdlog/spdlog.h>

#include "client/cli.h"
#include "common/exit_codes.h"
#include "common/fault_point.h"
#include "common/memory.h"
#include "discovery/models.h"

#ifndef LROD_VERSION
#define LROD_VERSION "unknown"
#endif

namespace lrod::cli {
namespace {
std::optional<absl::Status> g_result;
}  // namespace

void OnRun(CLI::App* sub, std::function<CommandResult()> fn) {
  sub->callback([fn = std::move(fn)]() { g_result = fn(); });
}

}  // namespace lrod::cli

int main(int argc, char** argv) {
  lrod::LimitMallocArenas();  // before any thread starts
  // A test build's fault point, before any thread that may reach it starts.
  if (const absl::Status armed = lrod::fault::ArmFromEnvironment(); !armed.ok()) {
    std::fprintf(stderr, "error: %s\n", std::string(armed.message()).c_str());
    return lrod::kExitUsage;
  }
  lrod::discovery::SilencePclConsole();  // ICP shortfalls are handled, not errors
  // Logs (warnings, and --verbose's events) go to stderr: stdout carries --json's output.
  spdlog::set_default_logger(spdlog::stderr_color_mt("lrod"));
  CLI::App app{
      "lrod: Lifelong Robotic Object Discovery. Finds the objects in RGB-D video without training,\n"
      "builds a 3D model of each and keeps them in a persistent object database."};
  app.set_version_flag("--version", std::string("lrod ") + LROD_VERSION);
  app.require_subcommand(1);
  lrod::cli::AddClusterCommands(app);
  lrod::cli::AddConstraintsCommand(app);
  lrod::cli::AddEvalCommand(app);
  lrod::cli::AddObjectsCommand(app);
  lrod::cli::AddRunCommand(app);
  lrod::cli::AddSimCommand(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    // CLI11 uses 0 for --help/--version and its own codes for usage errors: report those as 2.
    return code == 0 ? 0 : lrod::kExitUsage;
  }
  if (lrod::cli::g_result.has_value() && !lrod::cli::g_result->ok()) {
    std::fprintf(stderr, "error: %s\n", std::string(lrod::cli::g_result->message()).c_str());
    return lrod::ExitCodeFor(*lrod::cli::g_result);
  }
  return 0;
}
