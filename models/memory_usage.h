#pragma once
// The process's resident memory (Linux), for reports and progress lines.
#include <cstddef>

namespace cmg {

/// Resident set size now (bytes; 0 if /proc is unreadable).
std::size_t resident_bytes();
/// Largest resident set size so far (bytes): getrusage's ru_maxrss.
std::size_t peak_resident_bytes();
/// Address space now (bytes; what RLIMIT_AS bounds; 0 if /proc is unreadable).
std::size_t address_space_bytes();
/// The process's RLIMIT_AS (bytes), 0 when unlimited.
std::size_t address_space_limit();

}  // namespace cmg
