#pragma once
// Two levels of help for a subcommand with many options: --help shows its everyday options with
// their defaults and says that --help-all lists every option, grouped as its option table groups
// them, with their defaults.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace cmg::app {

/// Gives `app` --help (its positionals and the `everyday` options, named as on the command line:
/// "--seed") and --help-all (every option). Throws std::logic_error naming an everyday option
/// that `app` lacks, so the list cannot go stale silently.
void add_help_levels(CLI::App& app, const std::vector<std::string>& everyday);

}  // namespace cmg::app
