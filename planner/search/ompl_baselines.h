#pragma once
// OMPL 1.5 baselines over our clearance oracle (the peers of the paper's Table 1): RRTConnect,
// BKPIECE1, PRMstar and BITstar in an SE3StateSpace, with StateValidity as the state validity
// checker and a motion validator that certifies OMPL's own interpolation (lerp + slerp) with the
// oracle's displacement bound, so every accepted motion is valid throughout, not just sampled.
//
// Built as the separate library cmg_ompl (cmg_search builds without OMPL).
// Not reentrant: OMPL's random seed and log level are process-wide, so run one plan at a time.
#include <atomic>
#include <string>
#include <vector>

#include "planner/search/rrt_planner.h"

namespace cmg {

/// {"RRTConnect", "BKPIECE1", "PRMstar", "BITstar"} (OMPL's spelling, matched exactly).
std::vector<std::string> ompl_planner_names();
bool is_ompl_planner(const std::string& name);

/// Plans with the OMPL planner config.planner from start to goal (normalized chart, oracle
/// frame). Uses time_limit, seed (ompl::RNG::setSeed, global), translation_bounds (the
/// workspace box, else [-w, w]^3; widened to contain start and goal) and path_resolution; ignores threads, batch,
/// max_iterations and the CMG-specific parameters. Optimizing planners (PRMstar, BITstar) stop at
/// their first solution. `interrupt` (may be null) stops the search (status kAbort). The path
/// samples the certified slerp motions every path_resolution of travel and at most 0.02 rad apart:
/// the straight chart edges between its configurations stay close to those motions but are not
/// certified themselves (`cmg plan` re-validates the final path densely). Throws InputError for an
/// unknown planner name or a non-positive time limit or workspace.
PlanResult plan_ompl(const ClearanceOracle& oracle, const Config& start, const Config& goal,
                     const PlannerConfig& config, const std::atomic<bool>* interrupt = nullptr);

}  // namespace cmg
