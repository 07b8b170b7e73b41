#pragma once
// What `cmg plan` does with one search's path: shortcut, densify, exact repair, the independent
// dense re-validation and the exact check, and the report entries of each.
#include <atomic>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "app/plan_options.h"
#include "models/path.h"
#include "planner/path_tools.h"
#include "planner/problem_setup.h"

namespace cmg::app {

/// One search's post-processed path and its checks (cmg plan's report keys).
struct Processed {
  bool revalidated = false;  ///< the dense re-validation (planner's grid) passed
  bool interrupted = false;  ///< stopped before its checks finished (`path` is written, unchecked)
  bool exact_within = true;  ///< the exact check is within delta (or off)
  /// A success: valid on the grid and, unless the exact check is off, within delta by it.
  bool solved() const { return revalidated && exact_within; }
  double exact_depth = 0.0;  ///< the exact check's deepest point, normalized
  double max_penetration = 0.0;
  double seconds = 0.0;  ///< post-processing and checks
  nlohmann::json path_json = nullptr, reval_json = nullptr, exact_json = nullptr,
                 repair_json = nullptr;
  Path path;  ///< input units and frame
  std::string message;
};

/// Post-processes a search's path (normalized chart configurations, start to goal) and checks it.
/// The last pose is set to the goal pose unless the goal test is "disassembled"; the checks run on
/// the setup's threads. Once `stop` is set (Ctrl-C) the exact repair stops at its next pose and
/// the checks do not run: the result is `interrupted`, not solved.
Processed postprocess(const PreparedProblem& problem, const StateValidity& validity,
                      const PlanOptions& options, const std::vector<Config>& search_path,
                      std::uint64_t seed, const std::atomic<bool>* stop = nullptr);

/// The report's entry for one search (`attempts[i]`).
nlohmann::json attempt_json(std::uint64_t seed, const PlanResult& result, const Processed& p);

/// The explored tree as text: one node per line, "parent x y z qx qy qz qw" in input units and
/// the path files' frame (docs/formats.md).
std::string tree_text(const PlanResult& result, const Normalization& normalization,
                      const PathFrame& frame);

}  // namespace cmg::app
