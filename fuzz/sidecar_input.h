#pragma once
// The sidecar fuzz input (fuzz/inputs.h explains the pattern): apart because it needs sim/'s
// set-up reader (sim/replay_report.cpp; it uses no MuJoCo).
#include <filesystem>
#include <nlohmann/json.hpp>

#include "models/path.h"
#include "sim/replay.h"

namespace cmg::fuzz {

/// The sidecar of `path_file` as `cmg replay` reads it: read_sidecar, its problem_file, and the
/// set-up object.
inline void read_sidecar_input(const std::filesystem::path& path_file) {
  const nlohmann::json sidecar = read_sidecar(path_file);
  (void)sidecar_problem_file(sidecar, path_file);
  (void)sim::setup_from_json(sidecar.value("setup", nlohmann::json()));
}

}  // namespace cmg::fuzz
