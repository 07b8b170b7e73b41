#pragma once
// The one place where configuration structs meet the command line (JSON mapping lives next to
// each struct). Every option shows its default in --help.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "planner/geometry/exact_depth.h"
#include "planner/geometry/problem_setup.h"
#include "planner/pipeline/plan_options.h"
#include "planner/pipeline/planner_json.h"

namespace cmg::app {

/// Exit codes shared by every subcommand.
enum ExitCode : int {
  kOk = 0,
  kFailed = 1,      ///< ran, but the outcome is negative (no path, verification failed)
  kInputError = 2,  ///< bad input, parameters or usage
  kInterrupted = 130,
};

/// Adds the SDF, sampling and oracle options to a subcommand.
void add_setup_options(CLI::App& app, SetupOptions& options);
/// The SDF, sampling and oracle settings of a path's sidecar ("setup", how the path was
/// planned) into `options`, except those given on `app`'s command line (render, view).
void apply_sidecar_setup(const nlohmann::json& sidecar, const CLI::App& app, SetupOptions& options);
/// Where a path file's problem comes from: its sidecar (read when it exists, and required when
/// `problem_file` is empty) and the problem file (`problem_file` if given, else the sidecar's).
struct PathSource {
  nlohmann::json sidecar;
  std::filesystem::path problem_file;
};
PathSource path_source(const std::string& path_file, const std::string& problem_file);
/// Warns on stderr when the sidecar's normalization scale is not the loaded problem's.
void warn_if_rescaled(const nlohmann::json& sidecar, const Normalization& normalization);

/// For unsigned options (seeds): CLI11 would otherwise read "-1" as 2^64 - 1.
extern const CLI::Validator kNonNegativeInteger;
/// For bool options that take a value: CLI11 would otherwise read "-1" or "2" as a bool.
extern const CLI::Validator kBooleanWord;

/// Adds --exact-samples and --exact-below (the exact check of a path,
/// planner/geometry/exact_depth.h).
void add_exact_check_options(CLI::App& app, ExactPathConfig& config);

/// The names of the options of `app` given on its command line (after parsing), e.g. "--eta".
std::vector<std::string> given_options(const CLI::App& app);

/// Says on stderr what repair did to the problem's meshes and which are not closed surfaces
/// (planning goes on, inside by the winding number, depths near open edges less certain);
/// throws InputError naming the file for a mesh without an inside (require_inside).
void check_closed_meshes(const Problem& problem);

}  // namespace cmg::app
