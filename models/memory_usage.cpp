#include "models/memory_usage.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>

namespace cmg {

namespace {
// /proc/self/statm's first two fields (pages): address space and resident set.
bool statm(unsigned long& total, unsigned long& resident) {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return false;
  const int n = std::fscanf(f, "%lu %lu", &total, &resident);
  std::fclose(f);
  return n == 2;
}
}  // namespace

std::size_t resident_bytes() {
  unsigned long total = 0, resident = 0;
  return statm(total, resident) ? resident * static_cast<std::size_t>(sysconf(_SC_PAGESIZE)) : 0;
}

std::size_t address_space_bytes() {
  unsigned long total = 0, resident = 0;
  return statm(total, resident) ? total * static_cast<std::size_t>(sysconf(_SC_PAGESIZE)) : 0;
}

std::size_t address_space_limit() {
  rlimit rl{};
  if (getrlimit(RLIMIT_AS, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY) return 0;
  return static_cast<std::size_t>(rl.rlim_cur);
}

std::size_t peak_resident_bytes() {
  rusage ru{};
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0;
  return static_cast<std::size_t>(ru.ru_maxrss) * 1024;  // kilobytes on Linux
}

}  // namespace cmg
