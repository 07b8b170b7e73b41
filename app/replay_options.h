#pragma once
// `cmg replay`'s option table: every option's name, default and help text, the one place they
// meet the command line (the checks of each value: app/cmd_replay.cpp).
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "planner/geometry/exact_depth.h"
#include "sim/replay.h"

namespace cmg::app {

/// What `cmg replay` is given.
struct ReplayOptions {
  std::string path_file;
  std::string problem_file;  ///< overrides the sidecar's; the sidecar is then optional
  std::string report_file;
  std::string mjcf_file;
  std::string cache_dir;
  bool no_cache = false;
  bool json_output = false;
  int sdf_resolution = 0;
  std::string narrowphase = "epa";
  std::string goal_test;                   ///< given: overrides the sidecar's parameters.goal_test
  bool strict = false, no_strict = false;  ///< given: override the sidecar's parameters.strict
  sim::ReplayConfig config;
  ExactPathConfig exact;           ///< exact point depth at the path's deep poses
  std::vector<std::string> given;  ///< options given on the command line
};

/// Adds every `cmg replay` option, with its default in --help.
void add_replay_options(CLI::App& app, ReplayOptions& options);

/// The options `cmg replay --help` shows (--help-all shows all of them).
const std::vector<std::string>& replay_everyday_options();

}  // namespace cmg::app
