#pragma once
// `cmg plan`'s option table: every option's name, default and help text, the one place they
// meet the command line. The Python package reads the same table (python/plan_options_table.h).
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "app/options.h"
#include "planner/pipeline/plan_options.h"

namespace cmg::app {

/// Adds every `cmg plan` option, with its default in --help.
void add_plan_options(CLI::App& app, PlanOptions& options);

/// The options `cmg plan --help` shows (--help-all shows all of them).
const std::vector<std::string>& plan_everyday_options();

}  // namespace cmg::app
