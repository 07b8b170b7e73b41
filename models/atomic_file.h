#pragma once
// Atomic file output: write to a temporary file in the same folder, then rename over the target,
// so an interrupted run never leaves a half-written file.
#include <filesystem>
#include <string>
#include <string_view>

namespace cmg {

/// Writes `contents` to `file` atomically. Creates missing parent folders. Throws InputError.
void write_file_atomic(const std::filesystem::path& file, std::string_view contents);

/// Reads a whole file. Throws InputError naming the file when it cannot be read.
std::string read_file(const std::filesystem::path& file);

}  // namespace cmg
