#include "common/fault_point.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "absl/strings/str_cat.h"

namespace lrod::fault {
namespace {

constexpr char kVariable[] = "LROD_FAULT_POINT";

struct ArmedPoint {
  std::string name;
  uint64_t hit = 1;  // the arrival that kills
  std::atomic<uint64_t> arrivals{0};
};

// Set by Arm before the threads that reach points start. A point armed before is left
// allocated: a thread may still be reading it (tests arm several times in one process).
std::atomic<ArmedPoint*> g_armed{nullptr};

// At a normal exit, says so when the armed point was not reached often enough to kill: the
// process ran to its end, which a test that meant to crash it must not take for a pass.
void WarnIfNotReached() {
  const ArmedPoint* armed = g_armed.load();
  if (armed == nullptr) return;
  const std::string line = absl::StrCat("lrod: fault point '", armed->name, "' was armed for arrival ", armed->hit,
                                        " and reached ", armed->arrivals.load(), " times\n");
  (void)!::write(STDERR_FILENO, line.data(), line.size());
}

// The points' names, for an error message. (This abseil's string_view is its own type, not
// std's: StrCat is given std::string.)
std::string PointList() {
  std::string out;
  for (std::string_view p : kPoints) out += (out.empty() ? "" : ", ") + std::string(p);
  return out;
}

}  // namespace

absl::Status Arm(const std::string& spec) {
  g_armed.store(nullptr);
  if (spec.empty()) return absl::OkStatus();
  std::string_view name = spec;
  uint64_t hit = 1;
  if (const size_t colon = spec.rfind(':'); colon != std::string::npos) {
    name = name.substr(0, colon);
    const std::string count = spec.substr(colon + 1);
    const auto [end, error] = std::from_chars(count.data(), count.data() + count.size(), hit);
    if (error != std::errc() || end != count.data() + count.size() || hit == 0) {
      return absl::InvalidArgumentError(absl::StrCat(kVariable, "=", spec, ": '", count,
                                                     "' is not an arrival count (1, 2, ...)"));
    }
  }
  if (!IsKnown(name)) {
    return absl::InvalidArgumentError(absl::StrCat(kVariable, "=", spec, ": no fault point '", std::string(name),
                                                   "'; the points are ", PointList()));
  }
  if (!LROD_FAULT_POINTS) {
    return absl::InvalidArgumentError(absl::StrCat(
        kVariable, "=", spec, ": this build has no fault points (configure it with -DLROD_FAULT_POINTS=ON)"));
  }
  auto* armed = new ArmedPoint;
  armed->name = std::string(name);
  armed->hit = hit;
  static const bool registered = std::atexit(WarnIfNotReached) == 0;
  (void)registered;
  g_armed.store(armed);
  return absl::OkStatus();
}

absl::Status RefuseArming(std::string_view program) {
  const char* spec = std::getenv(kVariable);
  if (spec == nullptr || *spec == '\0') return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(kVariable, "=", spec, ": ", std::string(program),
                                                 " reaches no fault point; they are in the coordinator "
                                                 "(lrod-coordinator, lrod run)"));
}

absl::Status ArmFromEnvironment() {
  const char* spec = std::getenv(kVariable);
  return Arm(spec == nullptr ? std::string() : std::string(spec));
}

void Reached(std::string_view name) {
  ArmedPoint* armed = g_armed.load(std::memory_order_acquire);
  if (armed == nullptr || name != armed->name) return;
  const uint64_t arrival = armed->arrivals.fetch_add(1) + 1;
  if (arrival != armed->hit) return;
  // write(2), not stdio: nothing buffered, nothing flushed, as under kill -9.
  const std::string line = absl::StrCat("lrod: fault point '", std::string(name), "' reached (arrival ", arrival,
                                        "): killing this process with SIGKILL\n");
  (void)!::write(STDERR_FILENO, line.data(), line.size());
  ::kill(::getpid(), SIGKILL);
  ::pause();  // SIGKILL cannot be caught: the process ends here
}

}  // namespace lrod::fault
