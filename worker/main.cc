// lrod-worker: leases tasks from a coordinator and runs candidates, the local step and partial
// models on them (DESIGN.md §3).

#include <cstdio>
#include <thread>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "common/exit_codes.h"
#include "common/fault_point.h"
#include "common/memory.h"
#include "common/signals.h"
#include "discovery/models.h"
#include "proto/grpc_util.h"
#include "worker/worker.h"

int main(int argc, char** argv) {
  lrod::LimitMallocArenas();  // before any thread starts
  // The fault points are the coordinator's: a worker asked to stop at one refuses to start.
  if (const absl::Status armed = lrod::fault::RefuseArming("lrod-worker"); !armed.ok()) {
    std::fprintf(stderr, "error: %s\n", std::string(armed.message()).c_str());
    return lrod::kExitUsage;
  }
  lrod::discovery::SilencePclConsole();  // ICP shortfalls are handled, not errors
  CLI::App app{
      "lrod-worker: processes the sequences of lrod jobs. Registers with the coordinator, leases a\n"
      "task, streams its frames, finds candidates, builds the local similarity graph and partial\n"
      "models, commits them, and asks for the next. Keeps going while the coordinator restarts.\n"
      "SIGTERM: finish the tasks in hand and exit; a second SIGTERM gives them back at once."};
  std::string coordinator;
  lrod::worker::WorkerOptions options;
  double give_up_seconds = 0.0;
  app.add_option("--coordinator", coordinator, "host:port of lrod-coordinator")->required();
  app.add_option("--threads", options.threads, "tasks processed at the same time")
      ->capture_default_str()->check(CLI::Range(1, 256));
  app.add_option("--name", options.name, "name in the coordinator's logs (default host:pid)");
  app.add_option("--give-up-seconds", give_up_seconds,
                 "exit with an error once the coordinator was unreachable this long (0 = never)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : lrod::kExitUsage;
  }
  options.give_up_after_ms = static_cast<int64_t>(give_up_seconds * 1000.0);
  if (absl::Status valid = options.Validate(); !valid.ok()) {
    std::fprintf(stderr, "lrod-worker: error: %s\n", std::string(valid.message()).c_str());
    return lrod::kExitUsage;
  }
  lrod::BlockTerminationSignals();
  lrod::worker::Worker worker(lrod::wire::MakeChannel(coordinator), options);
  std::thread signals([&worker] {
    lrod::WaitForTerminationSignal();
    spdlog::info("stopping: finishing the tasks in hand (signal again to give them back)");
    worker.Stop(/*finish_current=*/true);
    lrod::WaitForTerminationSignal();
    worker.Stop(/*finish_current=*/false);
  });
  signals.detach();
  absl::Status status = worker.Run();
  if (!status.ok()) {
    std::fprintf(stderr, "lrod-worker: error: %s\n", std::string(status.message()).c_str());
    return lrod::ExitCodeFor(status);
  }
  return 0;
}
