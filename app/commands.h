#pragma once
#include <CLI/CLI.hpp>
#include <functional>

namespace cmg::app {

/// Each subcommand registers itself and returns the function that runs it (returns exit code).
using Runner = std::function<int()>;
Runner register_inspect(CLI::App& root);

}  // namespace cmg::app
