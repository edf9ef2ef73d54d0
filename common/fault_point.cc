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

// Set by Arm before the threads that reach points start; read-only afterwards.
ArmedPoint* g_armed = nullptr;

// The points' names, for an error message. (This abseil's string_view is not std's: StrCat and
// StrJoin take std::string.)
std::string PointList() {
  std::string out;
  for (std::string_view p : kPoints) out += (out.empty() ? "" : ", ") + std::string(p);
  return out;
}

}  // namespace

absl::Status Arm(const std::string& spec) {
  delete g_armed;
  g_armed = nullptr;
  if (spec.empty()) return absl::OkStatus();
  std::string_view name = std::string_view(spec);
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
  g_armed = new ArmedPoint;
  g_armed->name = std::string(name);
  g_armed->hit = hit;
  return absl::OkStatus();
}

absl::Status ArmFromEnvironment() {
  const char* spec = std::getenv(kVariable);
  return Arm(spec == nullptr ? std::string() : std::string(spec));
}

void Reached(std::string_view name) {
  ArmedPoint* armed = g_armed;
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
