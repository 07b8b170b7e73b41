#pragma once
// JSON mapping of the planner's configuration and statistics (one place, used by every command).
#include <nlohmann/json.hpp>

#include "models/mesh.h"
#include "planner/geometry/exact_depth.h"
#include "planner/postprocess/exact_repair.h"
#include "planner/search/rrt_planner.h"

namespace cmg {

nlohmann::json to_json(const ExtendConfig& c);
nlohmann::json to_json(const PlannerConfig& c);
nlohmann::json to_json(const PlanStats& s);
/// The "memory" object of a plan report: the process's peak resident memory and what the tree
/// and the boxes hold, per million of each (docs/bench.md, "Memory, and runs at the cap").
nlohmann::json memory_json(const PlanStats& stats);
/// The "exact_check" object of the plan and replay reports; `scale` = normalized units per input
/// unit (depths in input units, plus max_penetration_normalized).
nlohmann::json to_json(const ExactPathCheck& c, const ExactPathConfig& config, double delta,
                       double scale);
/// The "exact_repair" object of the plan report (depths in input units).
nlohmann::json to_json(const ExactRepairStats& s, const ExactRepairConfig& config, double scale);
/// A mesh's welding and defect counts, as `cmg inspect --json` and the plan report print them.
nlohmann::json mesh_json(const MeshReport& report);
/// What repair_mesh did, as mesh_json nests it under "repair".
nlohmann::json repair_json(const MeshRepairReport& report);

}  // namespace cmg
