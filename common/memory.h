#pragma once
// Process-wide memory settings for lrod's programs.

#include <optional>

namespace lrod {

// Caps glibc's malloc arenas at one per core. glibc gives a thread that finds the arenas busy a
// new one, up to 8 per core, and every arena keeps what its threads freed: lrod's many
// short-lived megabyte buffers (frames, candidates, models) spread over 16 arenas on 2 cores
// held 0.96 GB at the peak of a 10-minute `lrod run`, and 0.61 GB with 2 arenas, which was no
// slower (BENCHMARKS.md, session 6). Call it first in main, before any thread starts. When the
// MALLOC_ARENA_MAX environment variable is set, glibc's own reading of it stands and nothing
// is changed. Returns the cap it set, or nullopt (the variable was set, or not glibc).
std::optional<int> LimitMallocArenas();

}  // namespace lrod
