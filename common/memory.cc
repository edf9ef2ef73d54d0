#include "common/memory.h"

#include <algorithm>
#include <cstdlib>
#include <thread>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace lrod {

std::optional<int> LimitMallocArenas() {
#if defined(__GLIBC__)
  if (std::getenv("MALLOC_ARENA_MAX") != nullptr) return std::nullopt;
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (mallopt(M_ARENA_MAX, cores) != 1) return std::nullopt;
  return cores;
#else
  return std::nullopt;
#endif
}

}  // namespace lrod
