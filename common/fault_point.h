#pragma once
// Fault points (DESIGN.md §8): named places in the real code path, between two durable steps,
// where a test build can kill its own process as `kill -9` would. A test arms one point through
// the environment, runs the command until it dies there, and checks that the next run on the
// same data directory finishes with the objects of an uninterrupted run.
//
//   LROD_FAULT_POINT=complete_task.stored     the first time the point is reached
//   LROD_FAULT_POINT=complete_task.stored:2   the second time
//
// Only builds configured with -DLROD_FAULT_POINTS=ON (the default where tests are built, except
// in Release) compile the points in; elsewhere LROD_FAULT_POINT(...) checks its name at compile
// time and does nothing, and a process started with the variable set refuses to run
// (ArmFromEnvironment). The points are in the coordinator, so in lrod-coordinator and in `lrod
// run`; a process that ends without reaching its armed point says so on stderr at exit.

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "common/build_config.h"

namespace lrod::fault {

// Every fault point, in the order a job meets them. Each names the step just completed (or, for
// `.before_write`, the one about to be) and is used at exactly one place.
inline constexpr std::string_view kPoints[] = {
    // Coordinator, ingest: a batch of frames (and any sequence it closed) ...
    "ingest.before_write",     // ... is about to be written;
    "ingest.stored",           // ... is stored; the jobs following the stream have not taken
                               //     the sequences it closed, the client has no reply.
    // Coordinator, jobs and tasks.
    "submit.stored",           // a job and its tasks are stored, not yet queued or answered;
    "follow.stored",           // a job that follows an ingest stored the tasks of the sequences
                               //     the ingest closed, not yet queued;
    "lease.stored",            // a task's lease is stored, its worker not yet told;
    "complete_task.before_write",  // a task's partial models are checked, not yet stored;
    "complete_task.stored",    // they are stored with the task DONE; no reply, and after the
                               //     last task the global step is not yet scheduled;
    "expire.stored",           // expired leases are stored as failed attempts (their tasks
                               //     queued again, or the job FAILED), not yet leased;
    "recover.requeued",        // a restarted coordinator stored the leases it found and
                               //     queued again (reached only when there were some);
    // Coordinator, global step.
    "global.before_write",     // the objects are built, not yet stored;
    "global.stored",           // they are stored with the job SUCCEEDED; nobody told.
};

constexpr bool IsKnown(std::string_view name) {
  for (std::string_view p : kPoints) {
    if (p == name) return true;
  }
  return false;
}

// Reads LROD_FAULT_POINT (`name` or `name:N`, N >= 1) once, at the start of main. An unknown
// name, a bad N, or the variable set in a build without fault points is INVALID_ARGUMENT naming
// the variable: a test that meant to crash somewhere must not pass by running to the end.
absl::Status ArmFromEnvironment();

// For a program that has no fault points (lrod-worker): INVALID_ARGUMENT when the variable is
// set, so that it is not silently ignored.
absl::Status RefuseArming(std::string_view program);

// What ArmFromEnvironment does with the variable's value `spec` (empty: nothing armed). Before
// any thread that may reach a point starts; tests call it directly.
absl::Status Arm(const std::string& spec);

// Kills this process with SIGKILL, after one line on stderr, when `name` is the armed point and
// this is its N-th arrival; otherwise returns at once. Thread-safe.
void Reached(std::string_view name);

}  // namespace lrod::fault

#if LROD_FAULT_POINTS
#define LROD_FAULT_POINT(name)                                                        \
  do {                                                                                \
    static_assert(::lrod::fault::IsKnown(name), "not in lrod::fault::kPoints: " name); \
    ::lrod::fault::Reached(name);                                                     \
  } while (0)
#else
#define LROD_FAULT_POINT(name)                                                        \
  do {                                                                                \
    static_assert(::lrod::fault::IsKnown(name), "not in lrod::fault::kPoints: " name); \
  } while (0)
#endif
