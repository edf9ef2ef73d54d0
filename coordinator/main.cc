// lrod-coordinator: the gRPC server that owns the store, ingests streams, leases tasks to
// workers, runs the global step and answers queries (DESIGN.md §3).

#include <cstdio>
#include <filesystem>
#include <thread>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "common/exit_codes.h"
#include "common/fault_point.h"
#include "common/memory.h"
#include "common/signals.h"
#include "coordinator/coordinator.h"
#include "coordinator/service.h"
#include "coordinator/store_layout.h"
#include "discovery/models.h"

int main(int argc, char** argv) {
  lrod::LimitMallocArenas();  // before any thread starts
  // A test build's fault point, before any thread that may reach it starts.
  if (const absl::Status armed = lrod::fault::ArmFromEnvironment(); !armed.ok()) {
    std::fprintf(stderr, "error: %s\n", std::string(armed.message()).c_str());
    return lrod::kExitUsage;
  }
  lrod::discovery::SilencePclConsole();  // ICP shortfalls are handled, not errors
  CLI::App app{
      "lrod-coordinator: the lrod service's coordinator. Stores ingested streams in RocksDB under\n"
      "--data-dir, cuts them into sequences, leases one task per sequence to lrod-worker processes,\n"
      "runs the global step when a job's tasks are done and answers `lrod` clients. Restart it on\n"
      "the same --data-dir after a crash and it carries on. SIGTERM: stop leasing, finish the calls\n"
      "in flight, flush, exit 0."};
  std::string listen = "127.0.0.1:7070";
  std::string data_dir = "lrod-data";
  double lease_seconds = 20.0;
  uint32_t max_attempts = 3;
  double grace_seconds = 10.0;
  app.add_option("--listen", listen, "host:port to serve on (port 0 picks a free one)")->capture_default_str();
  app.add_option("--data-dir", data_dir, "directory of the store (created when missing)")->capture_default_str();
  app.add_option("--lease-seconds", lease_seconds, "how long a task lease lasts without a heartbeat")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--max-attempts", max_attempts, "default retry budget per task")
      ->capture_default_str()->check(CLI::Range(1u, 1000u));
  app.add_option("--grace-seconds", grace_seconds, "on SIGTERM, how long calls in flight may take")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : lrod::kExitUsage;
  }
  lrod::BlockTerminationSignals();
  auto fail = [](const absl::Status& status) {
    std::fprintf(stderr, "lrod-coordinator: error: %s\n", std::string(status.message()).c_str());
    return lrod::ExitCodeFor(status);
  };
  absl::StatusOr<std::unique_ptr<lrod::storage::Store>> store = lrod::coordinator::OpenDataDir(data_dir);
  if (!store.ok()) return fail(store.status());
  lrod::coordinator::CoordinatorOptions options;
  options.lease_ms = static_cast<int64_t>(lease_seconds * 1000.0);
  options.default_max_attempts = max_attempts;
  absl::StatusOr<std::unique_ptr<lrod::coordinator::Coordinator>> coordinator =
      lrod::coordinator::Coordinator::Open(store->get(), &lrod::SystemClock::Get(), options);
  if (!coordinator.ok()) return fail(coordinator.status());
  absl::StatusOr<lrod::coordinator::RunningServer> server =
      lrod::coordinator::StartServer(coordinator->get(), listen);
  if (!server.ok()) return fail(server.status());
  const std::string host = listen.substr(0, listen.rfind(':'));
  std::printf("lrod-coordinator listening on %s:%d, data dir %s\n", host.c_str(), server->port,
              std::filesystem::absolute(data_dir).c_str());
  std::fflush(stdout);

  const int signal = lrod::WaitForTerminationSignal();
  spdlog::info("signal {}: draining", signal);
  (*coordinator)->StopLeasing();
  server->Shutdown(static_cast<int64_t>(grace_seconds * 1000.0));
  absl::Status flushed = (*coordinator)->Flush();
  coordinator->reset();
  if (!flushed.ok()) return fail(flushed);
  spdlog::info("stopped cleanly");
  return 0;
}
