#include "app/oom_report.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>

namespace cmg::app {
namespace {

// Set before the risky work; read only by the handler (single-threaded use of the setter).
std::string report_file, temp_file, report_text;

}  // namespace

void set_oom_report(const std::filesystem::path& file, std::string text) {
  report_file = file.string();
  temp_file = report_file + ".oom.tmp";
  report_text = std::move(text);
}

bool write_oom_report() noexcept {
  if (report_file.empty()) return false;
  const int fd = ::open(temp_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  std::size_t done = 0;
  while (done < report_text.size()) {
    const ssize_t n = ::write(fd, report_text.data() + done, report_text.size() - done);
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  return done == report_text.size() && std::rename(temp_file.c_str(), report_file.c_str()) == 0;
}

}  // namespace cmg::app
