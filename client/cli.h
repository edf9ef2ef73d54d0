#pragma once
// How `lrod` subcommands plug into the one CLI11 application. Each command file adds its
// subcommand; main() dispatches and turns the returned status into the exit code.

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "absl/status/status.h"

namespace lrod::cli {

// What a subcommand's callback returns: OK, or an error printed as "error: <message>" with the
// exit code that lrod::ExitCodeFor gives it.
using CommandResult = absl::Status;

// Runs `fn` when `sub` is chosen; the status it returns is stored for main() to report.
void OnRun(CLI::App* sub, std::function<CommandResult()> fn);

// Adders, one per command family (client/cmd_*.cc).
// ingest, submit, status, jobs, cancel: the client of a running coordinator (cmd_cluster.cc).
void AddClusterCommands(CLI::App& app);
void AddConstraintsCommand(CLI::App& app);
void AddEvalCommand(CLI::App& app);
void AddObjectsCommand(CLI::App& app);
void AddRunCommand(CLI::App& app);
void AddSimCommand(CLI::App& app);

}  // namespace lrod::cli
