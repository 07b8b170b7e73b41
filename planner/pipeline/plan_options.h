#pragma once
// `cmg plan`'s settings (the command line's, Python's and C++ callers') and their validation.
// The table of names, defaults and help texts lives in app/plan_options.h (CLI11), which fills
// these structs.
#include <filesystem>
#include <string>
#include <vector>

#include "planner/geometry/exact_depth.h"
#include "planner/geometry/problem_setup.h"
#include "planner/postprocess/exact_repair.h"
#include "planner/postprocess/path_certifier.h"
#include "planner/search/rrt_planner.h"

namespace cmg {

/// The SDF, sampling and oracle settings plus where the SDF cache lives.
struct SetupOptions {
  SetupConfig config;
  bool no_cache = false;
  std::string cache_dir;
};

/// Resolves SetupOptions into a SetupConfig (cache folder default, validation).
SetupConfig resolve(const SetupOptions& options);
/// InputError for exact-check values outside their ranges.
void validate(const ExactPathConfig& config);

struct PlanOptions {
  std::string problem_file;
  std::string out_dir;
  SetupOptions setup;
  PlannerConfig planner;
  bool no_tangent_cone = false;
  std::string retraction = "gauss-newton-adam";
  std::string clustering = "greedy";
  int shortcut_attempts = 300;
  double output_resolution = 0.01;
  double validation_resolution = 0.001;
  ExactPathConfig exact;     ///< exact point depth of the written path's deep poses
  ExactRepairConfig repair;  ///< moves poses the exact depth puts beyond target x delta
  int exact_retries = 10;    ///< new searches when the exact check puts the path beyond delta
  /// The exact check accepts a path whose deepest point is shallower than this x delta. Another
  /// sample set reads a little deeper (up to 0.67 % of delta on 08862), but at 0.99 08862 cmg
  /// seed 1 found no path in 11 searches: 1 (no margin) stays the default.
  double exact_accept = 1.0;
  /// Strict mode (docs/planner.md "Strict mode"): valid means grid clearance > margin, and a
  /// path is solved only when the FCL certificate (planner/postprocess/path_certifier.h) passes it.
  bool strict = false;
  bool no_strict = false;       ///< --no-strict: delta's allowance even for an OMPL.app problem
  std::string margin = "auto";  ///< "auto" (strict_margin) or a clearance, normalized
  CertifierConfig certify;      ///< the strict certificate's discrete step (threads: the setup's)
  std::string workspace = "auto";  ///< "auto" (auto_workspace) or a half-width, normalized
  bool quiet = false;
  bool verify = false;  ///< replay in MuJoCo + FCL cross-check after planning
  bool render = false;  ///< write a frame strip after planning
  bool tree = false;    ///< write the explored tree (<name>.tree)
  /// The options given on the command line ("--eta", ...): resolve_planner refuses those the
  /// chosen planner does not read, which would otherwise do nothing.
  std::vector<std::string> given;
};

/// Strict mode by default for OMPL.app problem files (OMPL.app's criterion: no contact at
/// all) unless --no-strict; --strict and --no-strict together are an InputError.
void resolve_strict(PlanOptions& options);
/// The planner configuration the options give; InputError for a value out of range or an option
/// in `given` that the planner does not read (a cmg-only option with trrrt, say). With
/// `--workspace auto` the workspace is left for auto_workspace (it needs start and goal).
PlannerConfig resolve_planner(const PlanOptions& options);

/// Strict mode's margin (normalized): the number given, or for "auto" kAutoMarginCells x the
/// coarser grid spacing (static grid; the moving one too when the reverse direction is on).
double strict_margin(const PlanOptions& options, double static_spacing, double moving_spacing);
/// "auto" margin per grid spacing: the grid reads up to 0.3 h above the true distance near the
/// surface (docs/oracle.md, "Grid error against exact depth"), the samples miss up to 0.1 h more.
inline constexpr double kAutoMarginCells = 0.4;
/// Each strict retry multiplies the margin by this (a failed certificate means the margin did
/// not cover the grid's and samples' error somewhere on the path).
inline constexpr double kMarginGrowth = 1.5;

/// True when the planner is one of the OMPL baselines (and they are built).
bool uses_ompl(const PlannerConfig& config);

}  // namespace cmg
