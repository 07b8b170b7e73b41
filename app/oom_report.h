#pragma once
// The report `cmg plan` leaves when memory runs out: prepared before the work that may exhaust
// it, written by the out-of-memory handler (which may not allocate) in place of the full one.
#include <filesystem>
#include <string>

namespace cmg::app {

/// Registers `text` (a complete JSON report) to be written to `file` on out of memory.
void set_oom_report(const std::filesystem::path& file, std::string text);
/// Writes the registered report (temporary file + rename, no allocation); false if none.
bool write_oom_report() noexcept;

}  // namespace cmg::app
