#pragma once
// Shared pieces of the libFuzzer targets (docs/reliability.md). The loaders under test take file
// paths, so each input is written to a file in a per-process scratch folder first. InputError is
// the project's expected rejection of bad input; anything else escaping (another exception, a
// crash, a sanitizer report, a hang, a leak) is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "models/error.h"

namespace cmg::fuzz {

/// A folder of this process's own (several fuzzer workers may run at once), made on first use.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/cmg-fuzz-XXXXXX";
    if (!mkdtemp(pattern.data())) std::abort();
    return std::filesystem::path(pattern);
  }();
  return dir;
}

inline void write_bytes(const std::filesystem::path& file, const std::uint8_t* data,
                        std::size_t size) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) std::abort();  // the harness itself failed, not the code under test
}

/// Runs `body`; an InputError is the expected outcome for bad input and is swallowed.
template <class Body>
int expect_input_errors_only(Body&& body) {
  try {
    body();
  } catch (const cmg::InputError&) {
  }
  return 0;
}

}  // namespace cmg::fuzz
