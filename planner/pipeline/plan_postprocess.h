#pragma once
// What the plan pipeline (planner/pipeline/plan_pipeline.h) does with one search's path: shortcut,
// densify, exact repair, the independent dense re-validation and the exact check, and the report
// entries of each.
#include <atomic>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "models/path.h"
#include "planner/geometry/problem_setup.h"
#include "planner/pipeline/plan_options.h"
#include "planner/postprocess/path_tools.h"

namespace cmg {

/// One search's post-processed path and its checks (cmg plan's report keys).
struct Processed {
  bool revalidated = false;  ///< the dense re-validation (planner's grid) passed
  bool interrupted = false;  ///< stopped before its checks finished (`path` is written, unchecked)
  bool exact_within = true;  ///< the exact check is within delta (or off)
  bool strict = false;       ///< strict mode: the FCL certificate decides
  bool certified = false;    ///< strict: FCL found no contact at any pose or along any motion
  /// A success: valid on the grid and, unless the exact check is off, within delta by it; in
  /// strict mode certified by FCL.
  bool solved() const { return strict ? certified : revalidated && exact_within; }
  /// A checked path that is not a success: another search may give one (--exact-retries).
  bool retry_worth() const {
    return strict ? !interrupted && !path.poses.empty() && !certified
                  : revalidated && !exact_within;
  }
  double exact_depth = 0.0;  ///< the exact check's deepest point, normalized
  double max_penetration = 0.0;
  double seconds = 0.0;  ///< post-processing and checks
  nlohmann::json path_json = nullptr, reval_json = nullptr, exact_json = nullptr,
                 repair_json = nullptr, certificate_json = nullptr;
  Path path;  ///< input units and frame
  std::string message;
};

/// Post-processes a search's path (normalized chart configurations, start to goal) and checks it.
/// The last pose is set to the goal pose unless the goal test is "disassembled"; the checks run on
/// the setup's threads. Once `stop` is set (Ctrl-C) the exact repair stops at its next pose and
/// the checks do not run: the result is `interrupted`, not solved. In strict mode
/// (`certifier` given) the exact repair and the exact check are off and the certifier decides.
Processed postprocess(const PreparedProblem& problem, const StateValidity& validity,
                      const PlanOptions& options, const std::vector<Config>& search_path,
                      std::uint64_t seed, const std::atomic<bool>* stop = nullptr,
                      const PathCertifier* certifier = nullptr);

/// The report's entry for one search (`attempts[i]`).
nlohmann::json attempt_json(std::uint64_t seed, const PlanResult& result, const Processed& p);

/// The explored tree as text: one node per line, "parent x y z qx qy qz qw" in input units and
/// the path files' frame (docs/formats.md).
std::string tree_text(const PlanResult& result, const Normalization& normalization,
                      const PathFrame& frame);

}  // namespace cmg
