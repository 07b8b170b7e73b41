#pragma once
// JSON mapping of the planner's configuration and statistics (one place, used by every command).
#include <nlohmann/json.hpp>

#include "planner/rrt_planner.h"

namespace cmg {

nlohmann::json to_json(const ExtendConfig& c);
nlohmann::json to_json(const PlannerConfig& c);
nlohmann::json to_json(const PlanStats& s);

}  // namespace cmg
