#pragma once
// What `cmg replay` reads for a path file (the command line and the Python package share it):
// the sidecar, the problem it names, the file's pose frame, the poses, the set-up the path was
// planned with, and the goal test and strictness the sidecar records.
#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "models/path.h"
#include "models/problem.h"
#include "planner/geometry/problem_setup.h"

namespace cmg::sim {

struct ReplayInputOptions {
  std::string problem_file;  ///< overrides the sidecar's; the sidecar is then optional
  int sdf_resolution = 0;    ///< > 0: overrides the sidecar's
  int threads = 0;
  bool no_cache = false;
  std::string cache_dir;                   ///< empty: default_cache_dir()
  bool strict = false, no_strict = false;  ///< override the sidecar's parameters.strict
  /// Non-empty: overrides the sidecar's parameters.goal_test ("pose", "disassembled" or
  /// "none": the motion alone is judged, sim/replay.h).
  std::string goal_test;
  /// Called with the problem as loaded, before the grids are built (the command line's mesh
  /// warnings).
  std::function<void(const Problem&)> loaded;
};

struct ReplayInput {
  nlohmann::json sidecar;  ///< an empty object without a sidecar
  std::filesystem::path problem_file;
  PathFrame frame;
  Path path;
  SetupConfig setup;
  /// The problem with its grids; `prepared->interrupted` when the stop flag ended a grid build
  /// (then there is nothing to replay).
  std::shared_ptr<PreparedProblem> prepared;
  std::string goal_test = "pose";
  bool strict = false;
};

/// Reads it all; InputError for a missing sidecar without `problem_file`, or a bad sidecar key
/// (found before the grids are built). `stop` (may be null): Ctrl-C, polled by the grid builds.
ReplayInput read_replay_input(const std::filesystem::path& path_file,
                              const ReplayInputOptions& options,
                              const std::atomic<bool>* stop = nullptr);

}  // namespace cmg::sim
